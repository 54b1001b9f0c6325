# Optimisation and sensitivity study of a distal humeral hemiarthroplasty on the sample elbow
# (arthro optimize / arthro sensitivity; `arthro config defaults --study` lists every key).
joint: joint.yaml
implant:
  family: distal_humerus
  start: fit                 # the family fitted to the sample humerus' trochlea and capitellum
  # The parameters the kinematics determine: the axis position and the articular radii.
  # Widths, thickness and arc barely move the COR path (see docs/optimize.md) and stay at the fit.
  free: [axis_offset_y_mm, axis_offset_z_mm, capitellum_sagittal_radius_mm, trochlear_sulcus_radius_mm]
  # The fitted ridges stay fixed, so the sulcus must stay below the lower one (9.88 mm); axis
  # moves of 3 mm proximal made the sensitivity study's evaluations fail.
  bounds: {axis_offset_y_mm: [-2, 2], axis_offset_z_mm: [-2, 2], trochlear_sulcus_radius_mm: [7.5, 9.8], capitellum_sagittal_radius_mm: [10, 13]}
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
  samples: 6
  levels: 4
  factors: [axis_offset_y_mm, axis_offset_z_mm, capitellum_sagittal_radius_mm, trochlear_sulcus_radius_mm]
