#!/usr/bin/env bash
# The main job of the README on the bundled sample: installs what is missing, builds, and
# reconstructs the sample humerus scan into a closed 7 000-face mesh, then compares it with the
# ground truth. Outputs go to OUT_DIR (default out/sample).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/install-deps.sh"
"$here/scripts/build.sh"
arthro=${BUILD_DIR:-$here/build}/pipeline/arthro
out=${OUT_DIR:-$here/out/sample}
mkdir -p "$out"
sample=$here/samples/elbow
"$arthro" reconstruct "$sample/scans/humerus_scan.xyz" --out "$out/humerus.stl" --json "$out/humerus_reconstruct.json"
"$arthro" metrics "$out/humerus.stl" --reference "$sample/truth/humerus_truth.stl" --json "$out/humerus_vs_truth.json"
echo "wrote $out/humerus.stl, $out/humerus_reconstruct.json and $out/humerus_vs_truth.json"
