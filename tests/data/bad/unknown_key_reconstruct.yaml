cleanup:
  outlier_neigbours: 24
