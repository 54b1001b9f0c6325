family: distal_humerus
parameters:
  thickness_mm: 60
