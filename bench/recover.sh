#!/usr/bin/env bash
# The optimiser's recovery test at full budget: a synthetic patient whose distal humerus is the
# family member TRUTH (default: the defaults with the axis moved 1 mm proximal and 0.8 mm
# posterior, capitellum 12.2 mm, sulcus 9.5 mm), optimised from the defaults over the study's
# free parameters. Prints truth, recovered value and error per parameter, COR RMS, the
# objective's noise floor, evaluations and time.
# Usage: bench/recover.sh [BUILD_DIR] [TRUTH.yaml] [MAX_EVALUATIONS]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
arthro="$build/pipeline/arthro"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
truth="${2:-}"
if [[ -z "$truth" ]]; then
  truth="$out/truth.yaml"
  "$root/bench/synthetic_patient.sh" "$arthro" "$truth"
fi
cd "$root"
"$arthro" optimize recover --truth "$truth" --out "$out/run" --config samples/elbow/study.yaml --max-evaluations "${3:-120}" \
  --free axis_offset_y_mm axis_offset_z_mm capitellum_sagittal_radius_mm trochlear_sulcus_radius_mm --json "$out/r.json" -q
python3 - "$out/r.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print("| parameter | truth | start | recovered | error |")
print("|---|---|---|---|---|")
for p in r["parameters"]:
    print(f"| {p['name']} | {p['truth']} | {p['start']} | {p['recovered']:.3f} | {p['error']:+.3f} |")
print(f"\nCOR RMS at the optimum {r['cor_rms_mm']:.3f} mm; noise floor (truth moved by 1e-6 of each range) {r['noise_floor_cor_rms_mm']} mm; "
      f"{r['evaluations']} evaluations ({r['failed_evaluations']} failed), {r['time_s']:.0f} s, stop: {r['stop_reason']}")
PY
