#!/usr/bin/env bash
# Benchmark: reconstruction accuracy at the same face budget, arthro against the two peers a user
# would otherwise pick — Open3D's recipe (bench/open3d_recipe.py) and MeshLab 2020.09's screened
# Poisson (depth 9), its small components removed, + quadric edge collapse (bench/meshlab_poisson.mlx
# then bench/meshlab_decimate.mlx, run by meshlabserver under xvfb-run) — on the same scans, in
# one run. Each output against its ground-truth surface
# (arthro metrics, 200 000 samples): mean, p99 and largest (Hausdorff) distance, whether it is a
# closed 2-manifold, and the wall time of one run.
# Default scans: the sample's three (samples/elbow/scans, truths in samples/elbow/truth). With
# PATIENT (a folder with truth/BONE_truth.stl, e.g. samples/patient2) its truths are scanned
# here as the sample's were (arthro scan-sim: 30 000 points, sigma 0.05 mm, 1 % outliers, three
# 3 mm holes, seed 2026) unless it has scans/BONE_scan.xyz.
# Usage: bench/accuracy_vs_peers.sh [BUILD_DIR] [FACES] [PATIENT]   (prints a Markdown table)
# Needs Debian's meshlab, xvfb and python3-open3d (installed here when missing; root).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
faces=${2:-7000}
patient=${3:-$here/samples/elbow}
arthro=$build/pipeline/arthro
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
missing=()
command -v meshlabserver > /dev/null || missing+=(meshlab)
command -v xvfb-run > /dev/null || missing+=(xvfb xauth)
/usr/bin/python3 -c "import open3d" 2>/dev/null || missing+=(python3-open3d)
if ((${#missing[@]})); then
  echo "installing ${missing[*]} (Debian) for the peers" >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
sed "s/FACES/$faces/" "$here/bench/meshlab_decimate.mlx" > "$work/decimate.mlx"

echo "| bone | tool | faces | closed 2-manifold | mean mm | p99 mm | Hausdorff mm | wall s |"
echo "|---|---|---|---|---|---|---|---|"
for bone in humerus ulna radius; do
  scan=$patient/scans/${bone}_scan.xyz
  truth=$patient/truth/${bone}_truth.stl
  if [[ ! -f $scan ]]; then
    scan=$work/${bone}_scan.xyz
    "$arthro" scan-sim "$truth" --out "$scan" --points 30000 --noise-mm 0.05 --outliers 0.01 --holes 3 --hole-radius-mm 1.5 --seed 2026 -q
  fi
  # MeshLab writes its cache beside its input: a copy in the work folder.
  cp "$scan" "$work/scan.xyz"
  for tool in arthro open3d meshlab; do
    out=$work/${bone}_$tool.stl
    start=$(date +%s.%N)
    case $tool in
      arthro) "$arthro" reconstruct "$scan" --out "$out" --target-faces "$faces" -q ;;
      open3d) /usr/bin/python3 "$here/bench/open3d_recipe.py" "$scan" "$out" "$faces" > /dev/null ;;
      meshlab)
        (cd "$work" && xvfb-run -a meshlabserver -i scan.xyz -o poisson.ply -s "$here/bench/meshlab_poisson.mlx" > meshlab.log 2>&1 &&
          xvfb-run -a meshlabserver -i poisson.ply -o "$out" -s decimate.mlx >> meshlab.log 2>&1) || { cat "$work/meshlab.log" >&2; exit 1; } ;;
    esac
    wall=$(awk "BEGIN {printf \"%.2f\", $(date +%s.%N) - $start}")
    "$arthro" metrics "$out" --reference "$truth" --samples 200000 --json "$work/metrics.json" -q
    /usr/bin/python3 - "$work/metrics.json" "$bone" "$tool" "$wall" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
r = d["distance_to_reference_mm"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {d['faces']} | {'yes' if d['closed_manifold'] else 'no'} | {r['mean']:.4f} | {r['p99']:.4f} | {r['max']:.3f} | {sys.argv[4]} |")
PY
  done
done
