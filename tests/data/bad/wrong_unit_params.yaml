family: distal_humerus
parameters:
  capitellum_sagittal_radius_mm: {value: 1.2, unit: cm}
