#!/usr/bin/env bash
# The optimiser's recovery test at full budget: a synthetic patient whose distal humerus is the
# family member TRUTH (default: the defaults with the axis moved 1 mm proximal and 0.8 mm
# posterior, capitellum 12.2 mm, sulcus 9.5 mm), optimised from the defaults over the study's
# free parameters. Prints truth, recovered value and error per parameter, COR RMS, the
# objective's noise floor, evaluations and time, and for levenberg_marquardt its Jacobian's
# singular values.
# Usage: bench/recover.sh [BUILD_DIR] [TRUTH.yaml] [MAX_EVALUATIONS] [ALGORITHM]
#   ALGORITHM: the study's optimize.algorithm replaced (default: the study's own, bobyqa)
#   FREE="p1 p2 ..." (environment): the free parameters (default: the study's four)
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
study=samples/elbow/study.yaml
if [[ -n "${4:-}" ]]; then
  study="$out/study.yaml"
  sed -e "s|^joint: joint.yaml|joint: $root/samples/elbow/joint.yaml|" -e "s|algorithm: bobyqa|algorithm: $4|" samples/elbow/study.yaml > "$study"
  grep -q "algorithm: $4" "$study" || { echo "recover.sh: the study's algorithm line changed" >&2; exit 1; }
fi
read -r -a free <<< "${FREE:-axis_offset_y_mm axis_offset_z_mm capitellum_sagittal_radius_mm trochlear_sulcus_radius_mm}"
"$arthro" optimize recover --truth "$truth" --out "$out/run" --config "$study" --max-evaluations "${3:-120}" \
  --free "${free[@]}" --json "$out/r.json" -q
python3 - "$out/r.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print("| parameter | truth | start | recovered | error |")
print("|---|---|---|---|---|")
for p in r["parameters"]:
    print(f"| {p['name']} | {p['truth']} | {p['start']} | {p['recovered']:.3f} | {p['error']:+.3f} |")
print(f"\nCOR RMS at the optimum {r['cor_rms_mm']:.3f} mm; noise floor (truth moved by 1e-6 of each range) {r['noise_floor_cor_rms_mm']} mm; "
      f"{r['evaluations']} evaluations ({r['failed_evaluations']} failed), {r['time_s']:.0f} s, stop: {r['stop_reason']}")
if r.get("identifiability"):
    i = r["identifiability"]
    print("Jacobian singular values per full range:", ", ".join(f"{v:.3g}" for v in i["jacobian_singular_values_per_range"]))
    print("weakest combination (fractions of range):", ", ".join(f"{k} {v:+.2f}" for k, v in i["weakest_direction_fraction_of_range"].items()))
PY
