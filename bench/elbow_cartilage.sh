#!/usr/bin/env bash
# The sample elbow with its cartilage shaped (docs/joint_spec.md: conforming_cartilage,
# articular_surface), beside the sample as it is: the passive sweep in the equilibrium and the
# dynamic model. Prints a Markdown table: ROM, the finite-helical-axis COR path's sagittal range
# over the whole sweep and over 10-80 and 10-100 deg of flexion, the flexion axis' translation
# and rotation, the unloaded valgus-varus range (the table in docs/kinematics.md).
# The variants are copies of samples/elbow/joint.yaml in a scratch folder:
#   sample   as it is (since 2026-12-25 its ulna and radius shaped, the bone built up under them)
#   constant the sample's constant layers (its conforming_cartilage keys removed)
#   shaped   constant + conforming_cartilage: {} on ulna and radius (axis fitted to the trochlea)
#   fit239   + the humerus' articular surface as `arthro implant fit` fits it, cut_bone
#   fit180   the same fit with its articular arc set to 180 deg (the 239 deg fit overlaps the
#            trochlear notch at the spec's pose), the forearm 0.6 mm posterior, no cut
# Usage: bench/elbow_cartilage.sh [BUILD_DIR]   (default build/; about 1 min)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
arthro="$build/pipeline/arthro"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
sample="$root/samples/elbow"
# The spec with absolute mesh paths, so its copies can live in the scratch folder.
sed "s|mesh: truth/|mesh: $sample/truth/|" "$sample/joint.yaml" > "$out/sample.yaml"
"$arthro" implant fit "$sample/joint.yaml" --out "$out/fit239.params.yaml" -q
sed 's/articular_arc_deg: {value: [0-9.e+-]*/articular_arc_deg: {value: 180/' "$out/fit239.params.yaml" > "$out/fit180.params.yaml"
python3 - "$out" <<'PY'
import sys
out = sys.argv[1]
sample = open(out + '/sample.yaml').read()
# The constant layers: the sample without its own shaping (conforming_cartilage lines removed).
base = ''.join(line for line in sample.splitlines(True) if not line.lstrip().startswith('conforming_cartilage:'))
assert base != sample
open(out + '/constant.yaml', 'w').write(base)
def shaped(text, keys):
    return text.replace('    shell_spacing_mm: 2.5\n', '    shell_spacing_mm: 2.5\n    conforming_cartilage: {%s}\n' % keys)
def surface(text, params):
    at = '    cartilage_mm: 0.75\n    articular_mm: [{centre_mm: [6.1, -290.4, -12.3], radius_mm: 35}]'
    assert at in text
    return text.replace(at, at.replace('    articular_mm', '    articular_surface: {parameters: %s}\n    articular_mm' % params), 1)
open(out + '/shaped.yaml', 'w').write(shaped(base, ''))
open(out + '/fit239.yaml', 'w').write(surface(shaped(base, 'cut_bone: true'), out + '/fit239.params.yaml'))
fit180 = surface(shaped(base, ''), out + '/fit180.params.yaml')
for old, new in [('position_mm: [7.1, -289.4, -12.3]', 'position_mm: [6.5, -289.4, -12.3]'), ('position_mm: [6.1, -290.4, -12.3]', 'position_mm: [5.5, -290.4, -12.3]')]:
    assert old in fit180
    fit180 = fit180.replace(old, new)
open(out + '/fit180.yaml', 'w').write(fit180)
PY
echo "| spec | model | ROM deg | COR range mm (whole / 10-80 / 10-100 deg) | axis translation mm, rotation deg | valgus-varus range deg |"
echo "|---|---|---|---|---|---|"
for variant in sample constant shaped fit239 fit180; do
  for model in equilibrium dynamic; do
    dir="$out/$variant-$model"
    if ! "$arthro" simulate "$out/$variant.yaml" --model "$model" --protocol flexion-passive --out "$dir" -q 2> "$dir.err"; then
      echo "| $variant | $model | $(tr '\n' ' ' < "$dir.err" | cut -c1-160) | | | |"; continue
    fi
    "$arthro" analyze "$dir" --json "$dir.json" --no-plots -q
    python3 - "$variant" "$model" "$dir.json" <<'PY'
import json, math, sys
variant, model, path = sys.argv[1:]
r = json.load(open(path))
cor = r['cor_paths']['helical_axis']  # [flexion deg, x, y, ...] in the humerus frame [mm]
def span(lo, hi):
    p = [(c[1], c[2]) for c in cor if lo <= c[0] <= hi]
    return max((math.dist(a, b) for a in p for b in p), default=float('nan'))
print('| %s | %s | %.1f to %.1f | %.1f / %.1f / %.1f | %.1f, %.1f | %.1f |' % (
    variant, model, r['rom_deg']['extension'], r['rom_deg']['flexion'], r['cor_path_range_mm'], span(10, 80), span(10, 100),
    r['flexion_axis_translation_mm'], r['flexion_axis_rotation_deg'], r['valgus_varus_range_deg']))
PY
  done
done
