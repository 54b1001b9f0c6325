joint: ../../../samples/elbow/joint.yaml
optimize:
  max_evaluations: many
