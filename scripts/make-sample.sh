#!/usr/bin/env bash
# Regenerates samples/elbow from the OpenSim Arm26 bone meshes in samples/elbow/bones:
# a dense, smooth, closed ground truth of each bone and a seeded simulated digitizer scan of it.
# Deterministic: running it again reproduces the committed files byte for byte.
# Usage: scripts/make-sample.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
sample=$here/samples/elbow
for bone in humerus ulna radius; do
  # repair the low-poly source, then 3 levels of Loop subdivision (x64 faces), no smoothing
  "$build/make_ground_truth" "$sample/bones/arm_r_$bone.vtp" m "$sample/truth/${bone}_truth.stl" 3 0
  # 30 000 points, sigma 0.05 mm, 1 % outliers, three 3 mm missing patches, true normals
  "$build/pipeline/arthro" scan-sim "$sample/truth/${bone}_truth.stl" --out "$sample/scans/${bone}_scan.xyz" \
    --points 30000 --noise-mm 0.05 --outliers 0.01 --holes 3 --hole-radius-mm 1.5 --seed 2026 -q
done
