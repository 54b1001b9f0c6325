# arthro optimize / sensitivity study: every key with its default
joint: joint.yaml                  # the native joint spec (required; relative to this file)
implant:
  family: distal_humerus           # implant family (arthro implant defaults --family NAME)
  start: fit                       # fit (to the native bone), defaults, or a parameter file
  free: []                         # parameters the optimiser varies (empty: all)
  edge_mm: 1                       # implant mesh edge while optimising
  final_edge_mm: 0.5               # edge of the implant written at the optimum
  fit_region_mm: 4                 # bone vertices this close to the start surface are fitted
  seat_clearance_mm: 0.2           # forearm pushed off the implant to this clearance
  max_seat_mm: 5                   # more than this: the evaluation fails
optimize:
  algorithm: bobyqa              # bobyqa cobyla neldermead sbplx (local); direct_l crs2 isres (global)
  polish: bobyqa                 # local method after a global one (none: no polish)
  max_evaluations: 200
  max_time_s: 0                    # 0: no limit
  x_tolerance: 1e-04               # fraction of each parameter's range
  f_tolerance: 0                   # cost change (0: off)
  initial_step: 0.1                # fraction of each parameter's range
  global_fraction: 0.6             # share of the evaluations a global method may use
  seed: 1
  failure_penalty: 1000            # cost of an evaluation that failed
cost:
  cor_rms_per_mm: 1                # RMS distance of the COR paths at matched flexion
  rom_deficit_per_deg: 0.05        # ROM lost against the native (or rom_target_deg)
  laxity_per_deg: 0                # laxity at 90 deg outside the band (> 0 runs the laxity protocol)
  penetration_per_mm: 1            # bone-bone penetration beyond the allowance
  laxity_band_deg: [1.1974817918234204, 4.199780638308934]
  laxity_load_N: 7
  penetration_allowance_mm: 1
  cor_step_deg: 5.001921551492087
  min_overlap_deg: 45.00010522957486              # the COR paths must share this much flexion (after trimming)
  cor_trim_deg: 15.00003507652495                 # left out at each end of the shared flexion range
  cor_window_deg: 20.00195662801704               # rotation each helical axis spans
  # rom_target_deg: [0, 140]      # an explicit ROM target instead of the native ROM
sensitivity:
  method: sobol                  # local, morris, sobol
  samples: 256                     # sobol: base samples N (N(k+2) runs); morris: trajectories (r(k+1) runs)
  levels: 4                        # morris grid levels (even)
  step_fraction: 0.01             # local: finite-difference step, fraction of the range
  seed: 1
  bootstrap: 1000                  # sobol confidence intervals
  confidence: 0.95
  laxity: false                    # also measure laxity at 30 and 90 deg (runs the laxity protocol: 3 sweeps)
  factors: []                      # parameters varied (empty: implant.free)
  # nominal: best.yaml             # local method's point (default: the start)
