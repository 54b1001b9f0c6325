#pragma once
// A seeded simulated digitizer scan of a mesh, for samples, tests and benchmarks.
#include <cstdint>

#include "common/tri_mesh.h"

namespace arthro::mesh {

struct ScanSimConfig {
  int points = 30000;               ///< total points written, outliers included
  double noise_m = 0.05e-3;         ///< isotropic Gaussian noise, standard deviation per axis
  double outlier_fraction = 0.01;   ///< fraction of points spread uniformly in the enlarged box
  int holes = 3;                    ///< missing patches (no points within hole_radius of a centre)
  double hole_radius_m = 1.5e-3;
  bool normals = true;              ///< write the true surface normal of each point
  std::uint64_t seed = 1;

  template <class Visitor>
  void visit(Visitor& v) {
    v("points", points, "points in the scan, outliers included", 10, 100000000);
    v.length("noise_mm", noise_m, "Gaussian noise, standard deviation per axis", 0.0, 100.0);
    v("outlier_fraction", outlier_fraction, "fraction of points that are outliers", 0.0, 0.5);
    v("holes", holes, "missing patches", 0, 1000);
    v.length("hole_radius_mm", hole_radius_m, "radius of each missing patch", 0.0, 1e3);
    v("normals", normals, "write true surface normals");
    v("seed", seed, "random seed", 0, INT64_MAX);
  }
};

/// Samples points uniformly by area (outside the holes), adds noise, mixes in outliers
/// uniformly in the bounding box enlarged by 10 %, and gives outliers random unit normals.
/// Hole centres are surface points drawn from the same seed. The same mesh, config and seed
/// give the same cloud on every platform. Throws InputError for a mesh without area or a
/// config outside the ranges above.
PointCloud simulate_scan(const TriMesh& mesh, const ScanSimConfig& config);

}  // namespace arthro::mesh
