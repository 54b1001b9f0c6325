#!/usr/bin/env bash
# The benches' synthetic patient: the distal humerus family's defaults with the axis moved 1 mm
# proximal and 0.8 mm posterior, capitellum 12.2 mm, sulcus 9.5 mm — written as a parameter file.
# Usage: bench/synthetic_patient.sh ARTHRO OUT.yaml
set -euo pipefail
"$1" implant defaults --family distal_humerus | sed \
  -e 's/axis_offset_y_mm: {value: 0,/axis_offset_y_mm: {value: 1,/' \
  -e 's/axis_offset_z_mm: {value: 0,/axis_offset_z_mm: {value: -0.8,/' \
  -e 's/capitellum_sagittal_radius_mm: {value: 11.6,/capitellum_sagittal_radius_mm: {value: 12.2,/' \
  -e 's/trochlear_sulcus_radius_mm: {value: 9,/trochlear_sulcus_radius_mm: {value: 9.5,/' > "$2"
# Each edit must have found its line: a changed default would silently leave the patient at it.
for value in "axis_offset_y_mm: {value: 1," "axis_offset_z_mm: {value: -0.8," "capitellum_sagittal_radius_mm: {value: 12.2," "trochlear_sulcus_radius_mm: {value: 9.5,"; do
  grep -qF "$value" "$2" || { echo "synthetic_patient.sh: the family's defaults changed: '$value' not set" >&2; exit 1; }
done
