# The sample patient's right elbow: OpenSim Arm26 bones (the ground-truth surfaces in truth/),
# held together only by bone contact and the tissues below. Where each point comes from is in
# samples/elbow/README.md. Coordinates are millimetres in each bone's body frame (Arm26:
# X anterior, Y proximal, Z lateral; the ulna and radius frames have their origin at the
# Arm26 elbow joint centre).
name: right elbow (Arm26 bones)
side: right
gravity_m_per_s2: [0, -9.81, 0]     # standing, upper arm vertical
muscle_tone: 0.002                  # 0.2 % activation: keeps the muscle chains taut (moment arms)

solver:
  time_step_s: 0.001
  iterations: 50
output:
  rate_hz: 200

joint:
  proximal: humerus
  distal: ulna
  radius: radius
  centre_mm: [4.5, -289.0, -12.3]   # on the flexion axis (capitellum and trochlea fits; see README)
  max_displacement_mm: 20           # the 15 N valgus run subluxes the ulna by up to about 17 mm

bones:
  - name: humerus
    mesh: truth/humerus_truth.stl
    fixed: true
    contact_faces: 3000
    cartilage_mm: 0.75
    articular_mm: [{centre_mm: [6.1, -290.4, -12.3], radius_mm: 35}]
    landmarks_mm:
      medial_epicondyle: [-1.2, -282.7, -42.4]
      lateral_epicondyle: [0.8, -282.6, 18.9]
      head_centre: [0, 0, 0]
  - name: ulna
    mesh: truth/ulna_truth.stl
    position_mm: [7.1, -289.4, -12.3]   # Arm26 places it 1 mm posterior-distal of the seat: moved to where the notch fits the trochlea
    mass_kg: 0.83                     # ulna + forearm soft tissue; with the radius the Arm26 forearm + hand, 1.53 kg
    contact_faces: 3000
    cartilage_mm: 0.75
    articular_mm:                     # trochlear notch with olecranon and coronoid; radial notch
      - {centre_mm: [-9, 0, -1], radius_mm: 20}
      - {centre_mm: [-3, -15, 12], radius_mm: 10}
    shell_spacing_mm: 2.5
    # The notch's cartilage shaped to the trochlea over 0-140 deg, 0.5 mm clear of it, the
    # notch's floor built up by at most 2 mm where it lies deeper (README, "Cartilage"); the axis
    # is the one axis: fit finds with a 0.2 mm clearance (with 0.5 mm it finds one 0.07 deg and
    # 0.02 mm from it; a fit takes 3 s more per build)
    conforming_cartilage: {fill_bone_mm: 2.0, clearance_mm: 0.5, axis: {point_mm: [5.5638, -289.9502, -12.3743], direction: [0.017526, 0.039489, 0.999066]}}
    shaft_mm: [{centre_mm: [0, -60, 10], radius_mm: 45}]   # meets the humerus in extreme flexion
    shaft_spacing_mm: 6
    shell_sphere_radius_mm: 1.5
    angular_damping: 0.05
    landmarks_mm:
      ulnar_styloid: [-1.6, -245.7, 47.9]
      olecranon: [-12.5, 11.4, -0.9]
  - name: radius
    mesh: truth/radius_truth.stl
    position_mm: [6.1, -290.4, -12.3]
    mass_kg: 0.70                     # radius + hand (the hand articulates with the radius)
    contact_faces: 3000
    cartilage_mm: 1.0
    articular_mm: [{centre_mm: [1, -14, 22], radius_mm: 16}]
    shell_spacing_mm: 2.5
    conforming_cartilage: {fill_bone_mm: 2.0, clearance_mm: 0.5, axis: {point_mm: [5.5638, -289.9502, -12.3743], direction: [0.017526, 0.039489, 0.999066]}}   # the dish to the capitellum, the same way
    shaft_mm: [{centre_mm: [2, -60, 30], radius_mm: 45}]
    shaft_spacing_mm: 6
    shell_sphere_radius_mm: 1.5
    angular_damping: 0.05
    landmarks_mm:
      radial_styloid: [8.1, -247.3, 84.4]
      radial_head_centre: [1, -12, 22]

# Muscle bulk of the arm and forearm flexors, as one flat-ended cylinder in front of the humerus,
# ending 60 mm above the joint: the forearm meets it near 140 deg and it resists flexion as soft
# tissue does (bones alone would let the forearm fold past 180 deg beside the humerus). Until
# 2026-12-24 it ended 28 mm above the joint (to_mm y -262), and the forearm met its end face at
# about 120 deg (docs/kinematics.md).
bulk:
  - name: flexor_bulk
    from_mm: [38, -160, 0]
    to_mm: [38, -230, 0]
    radius_mm: 20

# Stiffness: Regan et al. 1991 (thesis Table A3.2). The anterior medial collateral and the
# lateral collateral complex (radial and lateral ulnar bundles) originate on the flexion axis,
# where they stay isometric (Morrey and An 1985): since 2026-12-25 their origins are on_axis, the
# points of the shaped cartilage's axis (the ulna's conforming_cartilage axis) nearest to where
# they are placed on the epicondyles (2.5 and 1.5 mm away); a patient adapted from this spec gets
# them on its own fitted axis. The reference strains of the collateral
# bundles and the capsule are calibrated (bench/calibrate_ligaments.py --axis-rotation,
# 2026-12-25: against the ROM, the 7 N laxity, its widening below 40 deg, the valgus-varus and
# the COR path ranges and the flexion axis' rotation; residuals in docs/kinematics.md). Straight bands (segments: 1): a segmented
# ligament this stiff needs nodes far heavier than tissue to stay stable at a 1 ms step.
ligaments:
  - name: anterior_medial_collateral
    origin: {bone: humerus, point_mm: [2.7, -290.4, -38.5], on_axis: true}
    insertion: {bone: ulna, point_mm: [-5.2, -20.2, -9.9]}
    stiffness_N_per_mm: 72.3
    reference_strain: 0.01            # calibrated (hand-set 0.04; 0.08 with the origin off the axis)
    damping_Ns_per_mm: 0.1
  - name: posterior_medial_collateral
    origin: {bone: humerus, point_mm: [-4.4, -285.8, -37.4]}
    insertion: {bone: ulna, point_mm: [-16.4, -1.9, -10.6]}
    stiffness_N_per_mm: 52.2
    reference_strain: -0.345          # calibrated (hand-set -0.35): slack in extension, taut beyond about 90 deg
    damping_Ns_per_mm: 0.1
  - name: radial_collateral
    origin: {bone: humerus, point_mm: [6.3, -287.3, 17.4], on_axis: true}
    insertion: {bone: radius, point_mm: [0.1, -13.9, 20.6]}    # via the annular ligament: the head's centre
    stiffness_N_per_mm: 15.5
    reference_strain: 0.08            # calibrated (hand-set 0.03); at the upper bound
    damping_Ns_per_mm: 0.1
  - name: lateral_ulnar_collateral
    origin: {bone: humerus, point_mm: [6.3, -287.3, 17.4], on_axis: true}
    insertion: {bone: ulna, point_mm: [-12.2, -37.8, 17.8]}
    stiffness_N_per_mm: 57.0
    reference_strain: 0.02            # calibrated (hand-set 0.03)
    damping_Ns_per_mm: 0.1
  # The annular ligament encircles the radial head from the anterior to the posterior margin
  # of the ulna's radial notch. A frictionless ring around the head pulls through its centre, so
  # each half is a band from a notch margin to the head's centre: the head turns freely in it.
  - name: annular_anterior
    origin: {bone: ulna, point_mm: [0.9, -16.0, 8.6]}
    insertion: {bone: radius, point_mm: [0.1, -13.9, 20.6]}
    stiffness_N_per_mm: 28.5
    reference_strain: 0.02
    damping_Ns_per_mm: 0.1
  - name: annular_posterior
    origin: {bone: ulna, point_mm: [-8.9, -15.1, 12.8]}
    insertion: {bone: radius, point_mm: [0.1, -13.9, 20.6]}
    stiffness_N_per_mm: 28.5
    reference_strain: 0.02
    damping_Ns_per_mm: 0.1
  # Anterior joint capsule (stiffness assumed): tightens in extension and holds the ulna
  # against posterior displacement, which this sample's bones (no coronoid hook in front of
  # the trochlea) do not resist.
  - name: anterior_capsule
    origin: {bone: humerus, point_mm: [6.4, -272.9, -6.3]}
    insertion: {bone: ulna, point_mm: [3.5, -14.8, -1.9]}
    stiffness_N_per_mm: 20.0
    reference_strain: 0.05            # calibrated (hand-set 0.0)
    damping_Ns_per_mm: 0.1
  # Distal radioulnar joint and interosseous membrane (stiffness assumed: not in Regan 1991):
  # without them the distal radius would swing free.
  - name: distal_radioulnar
    origin: {bone: ulna, point_mm: [4.9, -236.0, 47.2]}       # ulnar head centre (fovea): on the pronation axis
    insertion: {bone: radius, point_mm: [5.9, -227.9, 58.8]}
    stiffness_N_per_mm: 50.0
    reference_strain: 0.0
    damping_Ns_per_mm: 0.1
  - name: interosseous_membrane
    origin: {bone: ulna, point_mm: [-7.2, -120.9, 31.6]}
    insertion: {bone: radius, point_mm: [1.3, -120.0, 44.3]}
    stiffness_N_per_mm: 5.0
    reference_strain: 0.0
    damping_Ns_per_mm: 0.1
  - name: oblique_cord
    origin: {bone: ulna, point_mm: [-7.6, -40.1, 11.2]}
    insertion: {bone: radius, point_mm: [0.4, -63.7, 26.2]}
    stiffness_N_per_mm: 5.0
    reference_strain: 0.0
    damping_Ns_per_mm: 0.1

# Biceps, brachialis and triceps: Arm26 path points (the last ones fixed on the humerus, the
# insertions); the others placed from anatomy. Passive stiffness is small; max_force_N is the
# Arm26 / Holzbaur 2005 peak isometric force (summed over heads).
muscles:
  - name: biceps
    origin: {bone: humerus, point_mm: [22.8, -175.4, -6.3]}
    insertion: {bone: radius, point_mm: [7.5, -48.4, 21.8]}
    stiffness_N_per_mm: 0.3
    reference_strain: 0.0
    damping_Ns_per_mm: 0.0002
    segments: 6
    node_mass_g: 10
    max_force_N: 1059.9
  - name: brachialis
    origin: {bone: humerus, point_mm: [6.8, -173.9, -3.6]}
    via: [{bone: humerus, point_mm: [20, -285, -8]}]   # in front of the trochlea: the straight line runs through it
    insertion: {bone: ulna, point_mm: [-3.2, -23.9, 0.9]}
    stiffness_N_per_mm: 0.3
    reference_strain: 0.0
    damping_Ns_per_mm: 0.0002
    segments: 6
    node_mass_g: 10
    max_force_N: 987.3
  - name: brachioradialis
    origin: {bone: humerus, point_mm: [-2.0, -215.0, 8.0]}
    insertion: {bone: radius, point_mm: [3.7, -225.1, 81.1]}
    stiffness_N_per_mm: 0.3
    reference_strain: 0.0
    damping_Ns_per_mm: 0.0002
    segments: 6
    node_mass_g: 10
    max_force_N: 261.3
  - name: triceps
    origin: {bone: humerus, point_mm: [-31.8, -226.4, -12.2]}
    via: [{bone: humerus, point_mm: [-17.4, -267.6, -12.1]}]
    insertion: {bone: ulna, point_mm: [-21.9, 10.5, -0.8]}
    stiffness_N_per_mm: 0.3
    reference_strain: 0.0
    damping_Ns_per_mm: 0.0002
    segments: 8
    node_mass_g: 10
    max_force_N: 2047.1
  - name: pronator_teres
    origin: {bone: humerus, point_mm: [1.3, -272.9, -35.2]}
    insertion: {bone: radius, point_mm: [1.1, -119.6, 58.1]}
    stiffness_N_per_mm: 0.3
    reference_strain: 0.0
    damping_Ns_per_mm: 0.0002
    segments: 6
    node_mass_g: 10
    max_force_N: 566.2
  - name: extensor_carpi_radialis_longus
    origin: {bone: humerus, point_mm: [-3.0, -248.0, 10.0]}
    insertion: {bone: radius, point_mm: [-2.5, -234.7, 77.8]}
    stiffness_N_per_mm: 0.3
    reference_strain: 0.0
    damping_Ns_per_mm: 0.0002
    segments: 6
    node_mass_g: 10
    max_force_N: 304.9

protocols:
  settle:
    duration_s: 0.5
  flexion_passive:
    max_flexion_deg: 150
    min_flexion_deg: -10
    speed_deg_per_s: 90
    hold_s: 0.3
    servo_stiffness_Nm_per_deg: 0.1
    servo_damping_Nms_per_deg: 0.005
    max_torque_Nm: 4
    pronation_hold_Nm_per_deg: 0.05    # the examiner's hand holds the forearm in supination
    pronation_hold_damping_Nms_per_deg: 0.001
  flexion_active:                     # the flexors raise the forearm and let it down
    duration_s: 7
    groups:
      - muscles: [biceps, brachialis, brachioradialis]
        activation: [[0, 0], [3.0, 0.036], [4.0, 0.036], [7.0, 0]]
  laxity:
    loads_N: [7, 15]
    landmark: ulnar_styloid
    ramp_s: 0.2
