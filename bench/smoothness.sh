#!/usr/bin/env bash
# Is the implanted joint's motion a smooth function of the implant? For each free parameter of
# the recovery test (the study's four and the axis' two angles), the synthetic patient's implant
# moved by h = 1e-6, 1e-4 and 1e-2 of the parameter's range and by h/2 at 1e-3, and the COR RMS
# between that joint and the patient's (bench/cor_noise, the objective's measure). Smooth: the
# RMS grows in proportion to h (RMS / h the same at every h), with no floor. MODEL: equilibrium
# (default) or dynamic.
# Usage: bench/smoothness.sh [BUILD_DIR] [MODEL] [JOBS]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
model="${2:-equilibrium}"
jobs="${3:-2}"
arthro="$build/pipeline/arthro"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$root/bench/synthetic_patient.sh" "$arthro" "$work/truth.yaml"
"$arthro" implant defaults --family distal_humerus > "$work/defaults.yaml"
cd "$root"
for p in axis_offset_y_mm axis_offset_z_mm capitellum_sagittal_radius_mm trochlear_sulcus_radius_mm axis_varus_valgus_deg axis_internal_external_deg; do
  range=$(sed -n "s/^  $p: {value: [^,]*, unit: [^,]*, lower: \([^,]*\), upper: \([^}]*\)}.*/\1 \2/p" "$work/defaults.yaml" | awk '{ print $2 - $1 }')
  [[ -n "$range" ]] || { echo "smoothness.sh: no range for $p in the family's defaults" >&2; exit 1; }
  for f in 1e-6 1e-4 1e-3 5e-4 1e-2; do echo "$p $f $(awk -v r="$range" -v f="$f" 'BEGIN { printf "%.12g", r * f }')"; done
done > "$work/cases"
# shellcheck disable=SC2016
xargs -P "$jobs" -L 1 sh -c 'r=$("$0" samples/elbow/joint.yaml "'"$work/truth.yaml"'" "$1" "$3" --model "'"$model"'" | sed -n "s/^COR RMS \([0-9.]*\) mm.*/\1/p"); echo "$1 $2 $3 ${r:-failed}"' \
  "$build/bench/cor_noise" < "$work/cases" | sort -k1,1 -k2,2g > "$work/results"
echo "model: $model"
echo "| parameter | h / range | h | COR RMS [mm] | RMS / h [mm per unit] |"
echo "|---|---|---|---|---|"
awk '{ ratio = ($4 == "failed" || $3 == 0) ? "-" : sprintf("%.5g", $4 / $3); printf "| %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, ratio }' "$work/results"
