#!/usr/bin/env bash
# The main job of the README on the bundled sample: installs what is missing, builds, and runs
# the whole chain on samples/elbow/pipeline.yaml — the three bones rebuilt from their scans, the
# native elbow simulated, a distal humeral implant fitted, optimised and checked for EBM, a
# sensitivity study and the report. Outputs go to OUT_DIR (default out/sample); a second run
# reuses every stage.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/install-deps.sh"
"$here/scripts/build.sh"
arthro=${BUILD_DIR:-$here/build}/pipeline/arthro
out=${OUT_DIR:-$here/out/sample}
mkdir -p "$(dirname "$out")"
"$arthro" run "$here/samples/elbow/pipeline.yaml" --out "$out" --json "$out.run.json"
echo "open $out/report.html (numbers in $out/report.json; each stage in $out/NN-stage/)"
