#!/usr/bin/env bash
# Where the dynamic sample elbow comes to rest against the equilibrium model (docs/simulation.md,
# "Agreement of the two models"): the dynamic model with the equilibrium model's contact and
# chain law (solver.contact: elastic_foundation, solver.chains: whole_length) holds its servo at
# T and T - 15 deg for 4 s each, and build/bench/equilibrium_minima solves the equilibrium model
# (with wrapping chains) from the end of each hold. Prints, per hold, how far each bone moves to
# the rest it leads to and how that rest compares with the equilibrium sweep's.
# Usage: bench/model_agreement_holds.sh [BUILD_DIR] [TIME_STEP_S] [CHAINS] [T...]
#   defaults: build, 0.0005, whole_length, 30 60 90 120
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
step="${2:-0.0005}"
chains="${3:-whole_length}"
shift $(( $# < 3 ? $# : 3 ))
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(30 60 90 120)
arthro="$build/pipeline/arthro"
minima="$build/bench/equilibrium_minima"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
sample="$root/samples/elbow"
(sed "s|mesh: truth/|mesh: $sample/truth/|" "$sample/joint.yaml"; printf '\nequilibrium:\n  wrap: true\n') > "$work/wrap.yaml"
sed "s/^  iterations: 50/  iterations: 50\n  contact: elastic_foundation\n  chains: $chains/" "$sample/joint.yaml" |
  sed "s|mesh: truth/|mesh: $sample/truth/|" > "$work/dynamic.yaml"
grep -q "^  chains: $chains" "$work/dynamic.yaml" || { echo "model_agreement_holds: the sample's solver section moved" >&2; exit 1; }
"$arthro" simulate "$work/wrap.yaml" --model equilibrium --protocol flexion-passive --out "$work/eq" -q
for T in "${targets[@]}"; do
  "$arthro" simulate "$work/dynamic.yaml" --protocol flexion-passive --set solver.time_step_s="$step" \
    --set protocols.flexion_passive.speed_deg_per_s=30 --set protocols.flexion_passive.max_flexion_deg="$T" \
    --set protocols.flexion_passive.hold_s=4 --set protocols.flexion_passive.min_flexion_deg=$((T - 15)) --out "$work/dyn$T" -q
  "$minima" "$work/wrap.yaml" "$work/dyn$T" "$work/eq" holds equilibrium.max_iterations=400
done
