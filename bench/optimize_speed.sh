#!/usr/bin/env bash
# Speed of the implant optimisation on the sample elbow: `arthro optimize samples/elbow/study.yaml`
# (BOBYQA over the study's free parameters, from the fit): median time of one objective
# evaluation (implant, installation, implanted joint, passive sweep, analysis), time to the stop,
# evaluations per minute per core. Usage: bench/optimize_speed.sh [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
start=$(date +%s.%N)
"$build/pipeline/arthro" optimize "$root/samples/elbow/study.yaml" --out "$out/run" -q
end=$(date +%s.%N)
python3 - "$out/run/optimize.json" "$start" "$end" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
wall = float(sys.argv[3]) - float(sys.argv[2])
print("| evaluations | failed | median evaluation s | optimise s | whole command s | evaluations / min / core | stop | best cost | best COR RMS mm |")
print("|---|---|---|---|---|---|---|---|---|")
t = r["best_terms"]
print(f"| {r['evaluations']} | {r['failed_evaluations']} | {r['median_evaluation_time_s']} | {r['optimise_time_s']:.1f} | {wall:.1f} | "
      f"{r['evaluations_per_minute_per_core']} | {r['stop_reason']} | {r['cost']:.3f} | {t['cor_rms_mm']:.3f} |")
PY
