#!/usr/bin/env bash
# Mesh-density study of the sample elbow (issue: results "controllable by varying the density of
# the mesh"): the passive sweep at contact meshes of about 1 000, 3 000, 7 000 and 20 000 faces
# per bone, the shell spheres following the mesh (spacing 2.5 mm x sqrt(3000 / faces), radius
# 0.6 x spacing but at least the cartilage; the equilibrium model has no shells). Prints a
# Markdown table: ROM, COR path range (whole sweep and 10-80 deg of flexion), valgus-varus range,
# biceps moment-arm peak, shell spheres, wall time and real-time factor of the sweep.
# Usage: bench/elbow_mesh_density.sh [BUILD_DIR] [MODEL]   (default build/ dynamic; MODEL
# dynamic or equilibrium; about 15 s)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
model="${2:-dynamic}"
arthro="$build/pipeline/arthro"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "model: $model"
echo
echo "| faces per bone | shell spheres (ulna + radius) | ROM deg | COR range mm (helical, sagittal; whole / 10-80 deg) | valgus-varus range deg | biceps peak cm at deg | sweep wall s | x real time |"
echo "|---|---|---|---|---|---|---|---|"
for faces in 1000 3000 7000 20000; do
  read -r spacing radius_u radius_r < <(python3 -c "
import math
s = 2.5 * math.sqrt(3000 / $faces)
print('%.3f %.3f %.3f' % (s, max(0.75, 0.6 * s), max(1.0, 0.6 * s)))")
  dir="$out/$faces"
  "$arthro" simulate "$root/samples/elbow/joint.yaml" --model "$model" --protocol flexion-passive --out "$dir" --json "$dir.sim.json" -q \
    --set "bones.humerus.contact_faces=$faces" --set "bones.ulna.contact_faces=$faces" --set "bones.radius.contact_faces=$faces" \
    --set "bones.ulna.shell_spacing_mm=$spacing" --set "bones.radius.shell_spacing_mm=$spacing" \
    --set "bones.ulna.shell_sphere_radius_mm=$radius_u" --set "bones.radius.shell_sphere_radius_mm=$radius_r" || {
      echo "| $faces | simulation failed (see above) | | | | | | |"; continue; }
  "$arthro" analyze "$dir" --json "$dir.json" --no-plots -q || { echo "| $faces | analysis failed | | | | | | |"; continue; }
  python3 - "$faces" "$dir" "$model" <<'PY'
import json, math, sys
faces, d, model = sys.argv[1], sys.argv[2], sys.argv[3]
sim = json.load(open(d + '.sim.json')); rep = json.load(open(d + '.json')); rec = json.load(open(d + '/recording.json'))
build = rec['build']
spheres = sum(build[b].get('shell_spheres', 0) for b in ('ulna', 'radius')) if model == 'dynamic' else 0  # shells: dynamic only
b = rep['moment_arm_peak_cm'].get('biceps', {})
cor = rep['cor_paths']['helical_axis']  # [flexion deg, x, y, ...] in the humerus frame [mm]
p = [(c[1], c[2]) for c in cor if 10 <= c[0] <= 80]
early = max((math.dist(u, v) for u in p for v in p), default=float('nan'))
print('| %s | %s | %.1f to %.1f | %.2f / %.2f | %.2f | %s at %s | %.2f | %.2f |' % (faces, spheres if spheres else '-', rep['rom_deg']['extension'],
      rep['rom_deg']['flexion'], rep['cor_path_range_mm'], early, rep['valgus_varus_range_deg'],
      b.get('value', '-'), b.get('at_flexion_deg', '-'), sim['wall_s'], sim['real_time_factor']))
PY
done
