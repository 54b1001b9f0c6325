#include "mesh/reconstruct.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/cleanup.h"
#include "mesh/metrics.h"
#include "mesh/scan_sim.h"
#include "mesh/topology.h"
#include "support/shapes.h"

namespace arthro::mesh {
namespace {

// A scan of `shape` with 0.02 mm of noise and neither outliers nor holes.
PointCloud clean_scan(const TriMesh& shape, int points, bool normals) {
  ScanSimConfig sim;
  sim.points = points;
  sim.outlier_fraction = 0;
  sim.holes = 0;
  sim.noise_m = 0.02e-3;
  sim.normals = normals;
  return simulate_scan(shape, sim);
}

PointCloud sphere_scan(bool normals, int points = 6000) { return clean_scan(test::sphere(0.01, 5), points, normals); }

TEST(Reconstruct, poisson_gives_a_closed_sphere_close_to_the_truth) {
  const PointCloud scan = sphere_scan(true);
  Progress progress;
  const TriMesh m = reconstruct_surface(scan, average_spacing(scan.P), {}, progress);
  EXPECT_TRUE(topology(m).closed_manifold());
  const auto d = distance_stats(point_to_mesh_distances(m.V, test::sphere(0.01, 5)));
  EXPECT_LT(d.mean_m, 0.05e-3);
}

TEST(Reconstruct, fit_to_points_removes_poisson_bias) {
  const PointCloud scan = sphere_scan(true);
  Progress progress;
  const double spacing = average_spacing(scan.P);
  TriMesh m = reconstruct_surface(scan, spacing, {}, progress);
  const TriMesh truth = test::sphere(0.01, 6);
  const double before = distance_stats(point_to_mesh_distances(m.V, truth)).mean_m;
  const int moved = fit_to_points(m, scan, 48, 2 * spacing, 0.5 * spacing, 1.5, 0.9);
  const double after = distance_stats(point_to_mesh_distances(m.V, truth)).mean_m;
  EXPECT_GT(moved, m.num_vertices() * 9 / 10);
  EXPECT_LT(after, before);
  EXPECT_LT(after, 0.01e-3);
}

// A clean scan of `shape`, its Poisson surface, and that surface fitted to the scan with the
// given refit and cubic thresholds, against the shape.
struct FitTrial {
  PointCloud scan;
  double spacing;
  TriMesh start;
  FitTrial(const TriMesh& shape, int points) : scan(clean_scan(shape, points, true)), spacing(average_spacing(scan.P)) {
    Progress progress;
    start = reconstruct_surface(scan, spacing, {}, progress);
  }
  DistanceStats after(const TriMesh& shape, double refit_residual, double cubic_residual) const {
    TriMesh m = start;
    fit_to_points(m, scan, 48, 2 * spacing, 0.5 * spacing, refit_residual, cubic_residual);
    return distance_stats(point_to_mesh_distances(m.V, shape));
  }
};

TEST(Reconstruct, refitting_with_fewer_points_follows_edges_closer) {
  // A cube's edges bend faster than a quadric over 48 points follows: refitting where the
  // residual is high (threshold 1) brings those vertices closer than never refitting (100).
  const TriMesh cube = test::box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.02));
  const FitTrial trial(cube, 8000);
  const double never = trial.after(cube, 100, 0.0).p99_m, often = trial.after(cube, 1.0, 0.0).p99_m;
  EXPECT_LT(often, 0.9 * never) << "p99 " << often * 1e3 << " mm with refits, " << never * 1e3 << " mm without";
}

TEST(Reconstruct, a_cubic_fit_follows_a_surface_whose_curvature_changes) {
  // A flat ellipsoid's curvature changes fast across a 48-point neighbourhood of a sparse scan
  // near its rim: a quadric height field is biased there, a cubic (where it explains the
  // quadric's residual) much less. Measured 2026-12-25: mean 0.016 -> 0.011 mm, p99 0.069 ->
  // 0.044 mm.
  const TriMesh shape = test::ellipsoid(0.02, 0.012, 0.004, 6);
  const FitTrial trial(shape, 5000);
  const DistanceStats quadric = trial.after(shape, 1.5, 0.0), cubic = trial.after(shape, 1.5, 0.9);
  EXPECT_LT(cubic.mean_m, 0.8 * quadric.mean_m) << "mean " << cubic.mean_m * 1e3 << " mm with cubics, " << quadric.mean_m * 1e3 << " without";
  EXPECT_LT(cubic.p99_m, 0.8 * quadric.p99_m) << "p99 " << cubic.p99_m * 1e3 << " mm with cubics, " << quadric.p99_m * 1e3 << " without";
}

TEST(Reconstruct, advancing_front_needs_no_normals) {
  const PointCloud scan = sphere_scan(false, 3000);
  Progress progress;
  ReconstructConfig c;
  c.method = ReconstructionMethod::advancing_front;
  const TriMesh m = reconstruct_surface(scan, average_spacing(scan.P), c, progress);
  EXPECT_GT(m.num_faces(), 5000);
  EXPECT_LT(topology(m).boundary_edges, m.num_faces() / 20);
}

TEST(Reconstruct, poisson_without_normals_is_an_input_error) {
  Progress progress;
  const PointCloud scan = sphere_scan(false, 500);
  EXPECT_THROW(reconstruct_surface(scan, average_spacing(scan.P), {}, progress), InputError);
}

}  // namespace
}  // namespace arthro::mesh
