joint: ../../../samples/elbow/joint.yaml
optimize:
  initial_step: 7
