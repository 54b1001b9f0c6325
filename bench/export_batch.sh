#!/usr/bin/env bash
# A batch of 100 distal_humerus variants (seeded random radii, widths and thickness within the
# family's bounds) through `arthro export batch`: wall time on all cores, per-variant time, and a
# resumed second run. Usage: bench/export_batch.sh [BUILD_DIR] [JOBS]   (default build/, 0 = all cores)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
jobs="${2:-0}"
arthro="$build/pipeline/arthro"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
python3 - "$out/table.csv" <<'PY'
import random, sys
rng = random.Random(1)
rows = ["name,capitellum_sagittal_radius_mm,capitellar_width_mm,trochlear_sulcus_radius_mm,medial_ridge_radius_mm,trochlear_width_mm,thickness_mm"]
for i in range(100):
    rows.append(f"v{i:03d},{rng.uniform(10, 13):.3f},{rng.uniform(15, 19):.3f},{rng.uniform(8, 9.5):.3f},"
                f"{rng.uniform(11, 14):.3f},{rng.uniform(19, 25):.3f},{rng.uniform(2, 4):.3f}")
open(sys.argv[1], "w").write("\n".join(rows) + "\n")
PY
start=$(date +%s.%N)
"$arthro" export batch "$out/table.csv" --out "$out/parts" --jobs "$jobs" --profile ebm_ti6al4v --json "$out/r.json" -q
mid=$(date +%s.%N)
"$arthro" export batch "$out/table.csv" --out "$out/parts" --jobs "$jobs" --profile ebm_ti6al4v --json "$out/r2.json" -q
end=$(date +%s.%N)
python3 - "$out" "$start" "$mid" "$end" "$jobs" <<'PY'
import json, sys
out, start, mid, end, jobs = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
m = json.load(open(f"{out}/parts/manifest.json"))
faces = [r["faces"] for r in m["rows"] if r["faces"]]
r2 = json.load(open(f"{out}/r2.json"))
print(f"| variants | valid | faces per part (mean) | jobs | wall s | s per variant | resumed rerun s |")
print("|---|---|---|---|---|---|---|")
print(f"| {len(m['rows'])} | {m['valid']} | {sum(faces) / len(faces):.0f} | {jobs or 'all cores'} | {mid - start:.1f} | {(mid - start) / len(m['rows']):.2f} | {end - mid:.2f} ({r2['resumed']} resumed) |")
PY
