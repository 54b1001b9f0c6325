joint: ../../../mplaml
optimize:
?  initial_step: /7
