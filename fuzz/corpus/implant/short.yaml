family: distal_humerus
parameters:
  thickness_mm: 2.5
  trochlear_width_mm: {value: 20, lower: 18, upper: 24}
