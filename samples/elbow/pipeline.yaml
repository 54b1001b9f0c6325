# The whole chain on the sample elbow (arthro run samples/elbow/pipeline.yaml --out DIR):
# the three bones rebuilt from their simulated scans, the native joint simulated, a distal
# humeral hemiarthroplasty fitted and optimised, exported for EBM, and a report.
# `arthro config defaults --pipeline` lists every key; docs/pipeline.md explains the stages.
joint: joint.yaml
scans:
  bones:
    - {bone: humerus, scan: scans/humerus_scan.xyz, units: mm, reference: truth/humerus_truth.stl}
    - {bone: ulna, scan: scans/ulna_scan.xyz, units: mm, reference: truth/ulna_truth.stl}
    - {bone: radius, scan: scans/radius_scan.xyz, units: mm, reference: truth/radius_truth.stl}
stages:
  sensitivity: true
  both_models: true        # the native joint in the dynamic model too, beside the equilibrium one in the report
implant:
  family: distal_humerus
  start: fit
  # As samples/elbow/study.yaml: the axis position and the articular radii are free.
  free: [axis_offset_y_mm, axis_offset_z_mm, capitellum_sagittal_radius_mm, trochlear_sulcus_radius_mm]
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
  samples: 4
  levels: 4
export:
  profile: ebm_ti6al4v
  formats: [stl, 3mf]
report:
  playback_frames: 90
