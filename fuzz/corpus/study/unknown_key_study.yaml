joint: ../../../samples/elbow/joint.yaml
optimize:
  max_evaluation: 3
