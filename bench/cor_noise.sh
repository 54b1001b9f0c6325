#!/usr/bin/env bash
# The implanted sample elbow's COR noise floor by model variant: for each of the study's four
# free parameters, the truth moved by +1e-9, -1e-9 and +1e-6 of its unit, and the COR RMS between
# that joint and the truth's (bench/cor_noise). Variants: the sample as it is (rigid cartilage,
# decimated contact mesh), the implanted bone's full mesh for contact, spring-damper cartilage,
# 300 solver iterations, a notch congruent with the truth's trochlea. Prints one row per variant: smallest, median and largest COR RMS.
# Usage: bench/cor_noise.sh [BUILD_DIR] [TRUTH.yaml] [JOBS]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
tool="$build/bench/cor_noise"
jobs="${3:-2}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
truth="${2:-}"
if [[ -z "$truth" ]]; then
  truth="$work/truth.yaml"
  "$root/bench/synthetic_patient.sh" "$build/pipeline/arthro" "$truth"
fi
variants=("sample|" "full contact mesh|--full-contact-mesh" "full mesh, spring-damper cartilage 3e4 N/m, 2000 Ns/m|--full-contact-mesh --contact-stiffness-N-per-m 3e4 --contact-damping-Ns-per-m 2000" "300 solver iterations|--iterations 300" "congruent notch, full mesh|--congruent-notch --full-contact-mesh")
cd "$root"
for v in "${!variants[@]}"; do
  options="${variants[$v]#*|}"
  for p in axis_offset_y_mm axis_offset_z_mm capitellum_sagittal_radius_mm trochlear_sulcus_radius_mm; do
    for d in 1e-9 -1e-9 1e-6; do
      echo "$v $p $d${options:+ $options}"  # no trailing blank: xargs -L would join the next line
    done
  done
done > "$work/cases"
# One line per case: variant index and COR RMS.
# shellcheck disable=SC2016
xargs -P "$jobs" -L 1 sh -c 'v=$1; p=$2; d=$3; shift 3; r=$("$0" samples/elbow/joint.yaml "'"$truth"'" "$p" "$d" "$@" | sed -n "s/^COR RMS \([0-9.]*\) mm.*/\1/p"); echo "$v ${r:-failed} $p $d"' "$tool" < "$work/cases" > "$work/results"
echo "| variant | cases | COR RMS smallest | median | largest |"
echo "|---|---|---|---|---|"
for v in "${!variants[@]}"; do
  failed=$(awk -v v="$v" '$1 == v && $2 == "failed"' "$work/results" | wc -l)
  awk -v v="$v" '$1 == v && $2 != "failed" { print $2 }' "$work/results" | sort -g | awk -v name="${variants[$v]%%|*}" -v failed="$failed" \
    '{ x[++n] = $1 } END { printf "| %s | %d (%d failed) | %.2f mm | %.2f mm | %.2f mm |\n", name, n + failed, failed, x[1], (n % 2 ? x[(n + 1) / 2] : (x[n / 2] + x[n / 2 + 1]) / 2), x[n] }'
done
