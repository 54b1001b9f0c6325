#pragma once
// Point cloud cleanup before reconstruction: outliers out, optional thinning, normals in.
#include <cstdint>

#include "common/progress.h"
#include "common/tri_mesh.h"

namespace arthro::mesh {

struct CleanupConfig {
  /// Neighbours whose mean distance decides whether a point is an outlier.
  int outlier_neighbors = 24;
  /// A point is an outlier when its mean neighbour distance exceeds the cloud's mean by this
  /// many standard deviations (statistical outlier removal); <= 0 disables the filter.
  double outlier_sigma = 3.0;
  /// A point is also an outlier when it lies farther from the least-squares plane of its
  /// neighbours than this many times their RMS distance to it: this catches outliers close to
  /// the surface that the statistical test misses. <= 0 disables the test.
  double plane_outlier_sigma = 4.0;
  /// Grid simplification cell size [m]; 0 keeps every point.
  double grid_cell_m = 0.0;
  /// Neighbours for jet normal estimation and MST orientation (clouds without normals).
  int normal_neighbors = 18;

  template <class Visitor>
  void visit(Visitor& v) {
    v("outlier_neighbors", outlier_neighbors, "neighbours used by statistical outlier removal", 3, 1000);
    v("outlier_sigma", outlier_sigma, "remove points whose mean neighbour distance is this many standard deviations above the mean (0 = off)", 0.0, 100.0);
    v("plane_outlier_sigma", plane_outlier_sigma, "remove points farther from their neighbours' plane than this many RMS residuals (0 = off)", 0.0, 100.0);
    v.length("grid_cell_mm", grid_cell_m, "grid simplification cell size (0 = keep every point)", 0.0, 1e3);
    v("normal_neighbors", normal_neighbors, "neighbours for normal estimation and orientation when the scan has none", 6, 1000);
  }
};

struct CleanupReport {
  std::int64_t input_points = 0;
  std::int64_t outliers_removed = 0;        ///< by the statistical test
  std::int64_t plane_outliers_removed = 0;  ///< by the neighbour-plane test
  std::int64_t simplified_away = 0;
  bool normals_estimated = false;
  std::int64_t normals_unoriented_removed = 0;  ///< points MST could not orient, dropped
  double average_spacing_m = 0.0;               ///< mean distance to the 6 nearest neighbours
};

struct CleanupResult {
  PointCloud cloud;
  CleanupReport report;
};

/// Removes statistical outliers, optionally grid-simplifies, and estimates and orients normals
/// when the cloud has none (given normals are kept). Deterministic. Throws InputError when the
/// cloud has fewer points than the neighbourhoods need or is flat (all points on one plane).
CleanupResult clean_point_cloud(const PointCloud& cloud, const CleanupConfig& config, Progress& progress);

/// Mean distance from each point to its `k` nearest neighbours, averaged over the cloud [m].
double average_spacing(const Eigen::MatrixX3d& points, int k = 6);

}  // namespace arthro::mesh
