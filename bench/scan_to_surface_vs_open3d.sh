#!/usr/bin/env bash
# Benchmark: scan -> 7 000-face mesh, arthro vs Open3D's recipe, on the same simulated scans of
# the sample humerus (30 000 and 300 000 points), in one run on this machine. Reports medians of
# RUNS runs (default 3) for wall time and peak memory (GNU time), the per-step times of both,
# accuracy against the ground truth (arthro metrics, both tools' outputs), and the ratios: of the
# whole processes, and of each tool's own step times summed (Open3D in-process, without the
# interpreter's start and import).
# Usage: bench/scan_to_surface_vs_open3d.sh [BUILD_DIR]   (prints a Markdown report)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
arthro=$build/pipeline/arthro
runs=${RUNS:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if ! /usr/bin/python3 -c "import open3d" 2>/dev/null; then
  echo "installing python3-open3d (Debian) for the peer" >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends python3-open3d >&2
fi
truth=$here/samples/elbow/truth/humerus_truth.stl
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

echo "| points | tool | wall s (median of $runs) | peak MB | faces | closed | mean mm | p99 mm | Hausdorff mm |"
echo "|---|---|---|---|---|---|---|---|---|"
for points in 30000 300000; do
  scan=$work/scan_$points.xyz
  "$arthro" scan-sim "$truth" --out "$scan" --points $points --noise-mm 0.05 --outliers 0.01 --holes 3 --hole-radius-mm 1.5 --seed 7 -q
  declare -A wall mem own
  for tool in arthro open3d; do
    : > "$work/t"; : > "$work/m"; : > "$work/own"
    for r in $(seq "$runs"); do
      if [[ $tool == arthro ]]; then
        /usr/bin/time -f "%e %M" -o "$work/time" "$arthro" reconstruct "$scan" --out "$work/$tool.stl" --json "$work/arthro_$points.json" -q
      else
        /usr/bin/time -f "%e %M" -o "$work/time" /usr/bin/python3 "$here/bench/open3d_recipe.py" "$scan" "$work/$tool.stl" 7000 > "$work/open3d_$points.json"
      fi
      read -r s kb < "$work/time"
      echo "$s" >> "$work/t"
      # The tool's own step times summed (in-process: no interpreter start, import or process
      # start-up; what a caller already inside Python or arthro pays).
      /usr/bin/python3 -c "import json; print(sum(json.load(open('$work/${tool}_$points.json'))['timings_s'].values()))" >> "$work/own"
      if [[ $tool == arthro ]]; then
        # arthro resets the kernel's peak-RSS mark per step (GNU time then sees only the last
        # step): its report's largest step peak is the run's peak.
        /usr/bin/python3 -c "import json; print(round(json.load(open('$work/arthro_$points.json'))['peak_memory_total_mb']))" >> "$work/m"
      else
        echo $((kb / 1024)) >> "$work/m"
      fi
    done
    wall[$tool]=$(median < "$work/t"); mem[$tool]=$(median < "$work/m"); own[$tool]=$(median < "$work/own")
    "$arthro" metrics "$work/$tool.stl" --reference "$truth" --samples 200000 --json "$work/metrics.json" -q
    read -r faces closed mean p99 hd < <(/usr/bin/python3 -c "import json; d=json.load(open('$work/metrics.json')); r=d['distance_to_reference_mm']; print(d['faces'], d['closed_manifold'], r['mean'], r['p99'], r['max'])")
    echo "| $points | $tool | ${wall[$tool]} | ${mem[$tool]} | $faces | $closed (boundary edges $(/usr/bin/python3 -c "import json; print(json.load(open('$work/metrics.json'))['boundary_edges'])")) | $mean | $p99 | $hd |"
  done
  echo "| $points | ratio arthro/open3d (whole processes) | $(awk "BEGIN {printf \"%.2f\", ${wall[arthro]}/${wall[open3d]}}") | $(awk "BEGIN {printf \"%.2f\", ${mem[arthro]}/${mem[open3d]}}") | | | | | |"
  echo "| $points | ratio arthro/open3d (each tool's own steps: arthro $(printf %.2f "${own[arthro]}") s, open3d $(printf %.2f "${own[open3d]}") s, medians) | $(awk "BEGIN {printf \"%.2f\", ${own[arthro]}/${own[open3d]}}") | | | | | | |"
  echo
  echo "arthro steps at $points points (last run): $(/usr/bin/python3 -c "import json; d=json.load(open('$work/arthro_$points.json')); print(', '.join(f'{k} {v:.2f} s / {d[\"peak_memory_mb\"][k]:.0f} MB' for k, v in d['timings_s'].items()))")"
  echo
  echo "open3d steps at $points points (last run): $(/usr/bin/python3 -c "import json; d=json.load(open('$work/open3d_$points.json')); print(', '.join(f'{k} {v:.2f} s' for k, v in d['timings_s'].items()))")"
  echo
done
