# radial head replacement: cylindrical head with a spherical dish for the capitellum
family: radial_head
parameters:
  head_radius_mm: {value: 11, unit: mm, lower: 8, upper: 14}  # radius of the head
  head_height_mm: {value: 10, unit: mm, lower: 5, upper: 16}  # height of the head at its rim
  dish_radius_mm: {value: 12.5, unit: mm, lower: 8, upper: 25}  # radius of the spherical dish (about the capitellum's radius)
  dish_fraction: {value: 0.8, unit: 1, lower: 0.4, upper: 0.95}  # radius of the dish's rim as a fraction of the head radius
  stem_offset_mm: {value: 0, unit: mm, lower: -3, upper: 3}  # offset of the head's axis from the stem axis (along x)
