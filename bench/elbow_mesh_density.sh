#!/usr/bin/env bash
# Mesh-density study of the sample elbow (issue: results "controllable by varying the density of
# the mesh"): the passive sweep at contact meshes of about 1 000, 3 000, 7 000 and 20 000 faces
# per bone, the shell spheres following the mesh (spacing 2.5 mm x sqrt(3000 / faces), radius
# 0.6 x spacing but at least the cartilage). Prints a Markdown table: COR path range, valgus-varus
# range, biceps moment-arm peak, shell spheres, wall time and real-time factor of the sweep.
# Usage: bench/elbow_mesh_density.sh [BUILD_DIR]   (default build/)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
arthro="$build/pipeline/arthro"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "| faces per bone | shell spheres (ulna + radius) | COR range mm (helical, sagittal) | valgus-varus range deg | biceps peak cm at deg | sweep wall s | x real time |"
echo "|---|---|---|---|---|---|---|"
for faces in 1000 3000 7000 20000; do
  read -r spacing radius_u radius_r < <(python3 -c "
import math
s = 2.5 * math.sqrt(3000 / $faces)
print('%.3f %.3f %.3f' % (s, max(0.75, 0.6 * s), max(1.0, 0.6 * s)))")
  dir="$out/$faces"
  "$arthro" simulate "$root/samples/elbow/joint.yaml" --protocol flexion-passive --out "$dir" --json "$dir.sim.json" -q \
    --set "bones.humerus.contact_faces=$faces" --set "bones.ulna.contact_faces=$faces" --set "bones.radius.contact_faces=$faces" \
    --set "bones.ulna.shell_spacing_mm=$spacing" --set "bones.radius.shell_spacing_mm=$spacing" \
    --set "bones.ulna.shell_sphere_radius_mm=$radius_u" --set "bones.radius.shell_sphere_radius_mm=$radius_r" || {
      echo "| $faces | simulation failed (see above) | | | | | |"; continue; }
  "$arthro" analyze "$dir" --json "$dir.json" --no-plots -q || { echo "| $faces | analysis failed | | | | | |"; continue; }
  python3 - "$faces" "$dir" <<'PY'
import json, sys
faces, d = sys.argv[1], sys.argv[2]
sim = json.load(open(d + '.sim.json')); rep = json.load(open(d + '.json')); rec = json.load(open(d + '/recording.json'))
spheres = rec['build']['ulna']['shell_spheres'] + rec['build']['radius']['shell_spheres']
b = rep['moment_arm_peak_cm'].get('biceps', {})
print('| %s | %d | %.2f | %.2f | %s at %s | %.2f | %.2f |' % (faces, spheres, rep['cor_path_range_mm'], rep['valgus_varus_range_deg'],
      b.get('value', '-'), b.get('at_flexion_deg', '-'), sim['wall_s'], sim['real_time_factor']))
PY
done
