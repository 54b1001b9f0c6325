#!/usr/bin/env bash
# Regenerates samples/patient2/truth/ from samples/patient2/bones/ (byte for byte): each source
# mesh (metres) repaired by arthro and Loop-subdivided twice (x16 faces), no smoothing.
# Usage: scripts/make-patient2.sh [BUILD_DIR]   (default build/)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
patient=$here/samples/patient2
for bone in humerus ulna radius; do
  "$build/make_ground_truth" "$patient/bones/${bone}_rv.stl" m "$patient/truth/${bone}_truth.stl" 2 0
done
