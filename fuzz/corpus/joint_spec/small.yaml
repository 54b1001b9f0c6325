name: test joint
side: left
bones:
  - name: humerus
    mesh: h.stl
    fixed: true
    cartilage_mm: 0.5
    landmarks_mm: {medial_epicondyle: [0, 0, -20], lateral_epicondyle: [0, 0, 20], head_centre: [0, 300, 0]}
  - name: ulna
    mesh: u.stl
    position_mm: [1, 2, 3]
    cartilage_mm: 0.75
    landmarks_mm: {ulnar_styloid: [0, -250, 0], radial_styloid: [0, -250, 20]}
ligaments:
  - name: band
    origin: {bone: humerus, point_mm: [0, 0, 20]}
    insertion: {bone: ulna, point_mm: [0, -20, 20]}
    stiffness_N_per_mm: 50
    reference_strain: 0.02
joint: {proximal: humerus, distal: ulna}
protocols:
  flexion_passive: {max_flexion_deg: 120, speed_deg_per_s: 60}
