#!/usr/bin/env bash
# Repair + write of a defective 1 000 000-triangle mesh, arthro side by side with admesh on the
# same file: wall time and peak memory (median of RUNS runs each), and their ratios. The mesh is
# the distal_humerus implant at 0.09 mm edges (about 1.08 M triangles) with 1 % of its triangles
# flipped and 1 in 5 000 deleted (about 200 holes). admesh runs its default full repair (exact
# and nearby stitching, unconnected facets, hole filling, normal directions and values) and
# writes binary STL, as `arthro repair` does.
# Usage: bench/repair_vs_admesh.sh [BUILD_DIR] [RUNS]   (default build/ 3)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
runs="${2:-3}"
arthro="$build/pipeline/arthro"
command -v admesh >/dev/null || { echo "needs admesh (scripts/install-deps.sh)" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

"$arthro" implant defaults --family distal_humerus > "$out/p.yaml"
"$arthro" implant make "$out/p.yaml" --edge-mm 0.09 --out "$out/clean.stl" -q
# Inject the defects with the standard library only (binary STL: 84-byte header, 50-byte records).
python3 - "$out/clean.stl" "$out/defective.stl" <<'PY'
import struct, sys
data = open(sys.argv[1], 'rb').read()
n = struct.unpack_from('<I', data, 80)[0]
records = []
for i in range(n):
    r = bytearray(data[84 + 50 * i: 134 + 50 * i])
    if i % 5000 == 4999:
        continue
    if i % 100 == 0:  # swap the second and third corners: flipped triangle
        r[24:36], r[36:48] = r[36:48], r[24:36]
    records.append(bytes(r))
open(sys.argv[2], 'wb').write(data[:80] + struct.pack('<I', len(records)) + b''.join(records))
print(f"input: {len(records)} triangles ({n - len(records)} deleted, {(n + 99) // 100} flipped)", file=sys.stderr)
PY

measure() {  # prints "seconds max_rss_kb" for one run of the command
  /usr/bin/time -f "%e %M" -o "$out/time" "$@" > "$out/log" 2>&1 || { cat "$out/log" >&2; return 1; }
  cat "$out/time"
}
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR + 1) / 2)]}'; }
fastest() { sort -g | head -1; }

for tool in arthro admesh; do
  : > "$out/$tool.t"; : > "$out/$tool.m"
  for _ in $(seq "$runs"); do
    if [[ $tool == arthro ]]; then
      # arthro resets the kernel's peak counter per step (for its per-step figures), so GNU time
      # under-reports it: its own report carries the whole-run peak.
      read -r s _ < <(measure "$arthro" repair "$out/defective.stl" --out "$out/a.stl" --json "$out/a.json" -q)
      kb=$(python3 -c "import json; print(json.load(open('$out/a.json'))['peak_memory_total_mb'] * 1024)")
    else
      read -r s kb < <(measure admesh --write-binary-stl="$out/b.stl" "$out/defective.stl")
    fi
    echo "$s" >> "$out/$tool.t"; echo "$kb" >> "$out/$tool.m"
  done
done
ta=$(median < "$out/arthro.t"); ma=$(median < "$out/arthro.m"); fa=$(fastest < "$out/arthro.t")
tb=$(median < "$out/admesh.t"); mb=$(median < "$out/admesh.m"); fb=$(fastest < "$out/admesh.t")
python3 - "$out/a.json" "$ta" "$ma" "$tb" "$mb" "$runs" "$fa" "$fb" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
ta, ma, tb, mb, runs = float(sys.argv[2]), float(sys.argv[3]) / 1024, float(sys.argv[4]), float(sys.argv[5]) / 1024, sys.argv[6]
fa, fb = float(sys.argv[7]), float(sys.argv[8])
print(f"arthro repair: printable={r['printable']} faces {r['input']['faces']} -> {r['result']['faces']}, fixes "
      + ", ".join(f"{k} {v}" for k, v in r['fixes'].items() if v))
print(f"arthro steps (last run): " + ", ".join(f"{k} {v:.2f} s" for k, v in r['timings_s'].items()))
print()
print(f"| tool | wall s (median of {runs}) | fastest s | peak memory MB |")
print("|---|---|---|---|")
print(f"| arthro repair (repair + verify + write) | {ta:.2f} | {fa:.2f} | {ma:.0f} |")
print(f"| admesh (default repair + write) | {tb:.2f} | {fb:.2f} | {mb:.0f} |")
print(f"| ratio arthro / admesh | {ta / tb:.2f} | {fa / fb:.2f} | {ma / mb:.2f} |")
PY
