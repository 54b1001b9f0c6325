#!/usr/bin/env bash
# Times `arthro run samples/elbow/pipeline.yaml` from an empty run folder RUNS times (default 3)
# and once more with every stage cached; prints each stage's median time and the whole run's.
# Usage: bench/pipeline_sample.sh [RUNS]     (build first: scripts/build.sh)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
arthro=${BUILD_DIR:-$here/build}/pipeline/arthro
runs=${1:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for i in $(seq "$runs"); do
  rm -rf "$work/out"
  start=$(date +%s.%N)
  "$arthro" run "$here/samples/elbow/pipeline.yaml" --out "$work/out" -q --json "$work/run_$i.json"
  end=$(date +%s.%N)
  echo "$end - $start" | bc > "$work/wall_$i"
done
start=$(date +%s.%N)
"$arthro" run "$here/samples/elbow/pipeline.yaml" --out "$work/out" -q --json "$work/cached.json"
end=$(date +%s.%N)
cached=$(echo "$end - $start" | bc)
/usr/bin/python3 - "$work" "$runs" "$cached" <<'PY'
import json, statistics, sys
work, runs, cached = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
per = {}
for i in range(1, runs + 1):
    for s in json.load(open(f"{work}/run_{i}.json"))["stages"]:
        if s["status"] == "ran":
            per.setdefault(s["stage"], []).append(s["seconds"])
walls = [float(open(f"{work}/wall_{i}").read()) for i in range(1, runs + 1)]
print(f"arthro run samples/elbow/pipeline.yaml, {runs} runs from an empty folder (median s):")
for stage, t in per.items():
    print(f"  {stage:12s} {statistics.median(t):8.2f}   (runs: {', '.join(f'{x:.2f}' for x in t)})")
print(f"  {'whole run':12s} {statistics.median(walls):8.2f}   (runs: {', '.join(f'{x:.2f}' for x in walls)})")
print(f"  every stage cached: {cached:.2f} s")
PY
