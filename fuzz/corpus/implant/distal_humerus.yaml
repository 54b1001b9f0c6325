# distal humeral hemiarthroplasty: trochlea and capitellum as one shell swept about the flexion axis
family: distal_humerus
parameters:
  capitellum_sagittal_radius_mm: {value: 11.6, unit: mm, lower: 8, upper: 16}  # radius of the capitellum in the sagittal plane (about the flexion axis)
  capitellum_transverse_radius_mm: {value: 14, unit: mm, lower: 9, upper: 24}  # radius of the capitellum across the axis (transverse curvature)
  capitellar_width_mm: {value: 17, unit: mm, lower: 11, upper: 23}  # medial-lateral width of the capitellum
  trochlear_sulcus_radius_mm: {value: 9, unit: mm, lower: 6, upper: 13}  # radius of the trochlear groove's floor about the axis
  medial_ridge_radius_mm: {value: 12.5, unit: mm, lower: 8, upper: 18}  # radius of the medial trochlear ridge about the axis
  lateral_ridge_radius_mm: {value: 10.5, unit: mm, lower: 7, upper: 16}  # radius of the lateral trochlear ridge about the axis
  trochlear_width_mm: {value: 22, unit: mm, lower: 16, upper: 28}  # medial-lateral width of the trochlea
  axis_offset_x_mm: {value: 0, unit: mm, lower: -3, upper: 3}  # shift of the flexion axis along itself (lateral +)
  axis_offset_y_mm: {value: 0, unit: mm, lower: -3, upper: 3}  # shift of the flexion axis proximal (+) or distal
  axis_offset_z_mm: {value: 0, unit: mm, lower: -3, upper: 3}  # shift of the flexion axis anterior (+) or posterior
  axis_varus_valgus_deg: {value: 0, unit: deg, lower: -10, upper: 10}  # tilt of the flexion axis in the coronal plane (about the anterior axis)
  axis_internal_external_deg: {value: 0, unit: deg, lower: -10, upper: 10}  # turn of the flexion axis in the transverse plane (about the long axis)
  thickness_mm: {value: 3, unit: mm, lower: 1, upper: 6}  # thinnest radial thickness: the bed is a cylinder this far inside the smallest articular radius
  articular_arc_deg: {value: 240, unit: deg, lower: 150, upper: 300}  # angle the articular surface wraps about the axis, centred distally
