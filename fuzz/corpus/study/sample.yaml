# Optimisation and sensitivity study of a distal humeral hemiarthroplasty on the sample elbow
# (arthro optimize / arthro sensitivity; `arthro config defaults --study` lists every key).
joint: joint.yaml
implant:
  family: distal_humerus
  start: fit                 # the family fitted to the sample humerus' trochlea and capitellum
  # The parameters the kinematics determine: the axis position and the articular radii.
  # Widths, thickness and arc barely move the COR path (see docs/optimize.md) and stay at the fit.
  free: [axis_offset_y_mm, axis_offset_z_mm, capitellum_sagittal_radius_mm, trochlear_sulcus_radius_mm]
  edge_mm: 1.0
optimize:
  algorithm: bobyqa
  max_evaluations: 80
  x_tolerance: 0.002
  initial_step: 0.15
  failure_penalty: 100
cost:
  cor_rms_per_mm: 1
  rom_deficit_per_deg: 0.05
  penetration_per_mm: 1
sensitivity:
  method: morris
  samples: 4
  levels: 4
  factors: [axis_offset_y_mm, axis_offset_z_mm, capitellum_sagittal_radius_mm, trochlear_sulcus_radius_mm]
