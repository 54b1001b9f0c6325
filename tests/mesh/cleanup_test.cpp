#include "mesh/cleanup.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/metrics.h"
#include "mesh/scan_sim.h"
#include "support/shapes.h"

namespace arthro::mesh {
namespace {

TEST(Cleanup, removes_outliers_and_keeps_the_surface) {
  const TriMesh s = test::sphere(0.01, 4);
  ScanSimConfig sim;
  sim.points = 8000;
  sim.outlier_fraction = 0.02;
  sim.holes = 0;
  const PointCloud scan = simulate_scan(s, sim);
  Progress progress;
  const CleanupResult r = clean_point_cloud(scan, {}, progress);
  const auto d = point_to_mesh_distances(r.cloud.P, s);
  const auto far = std::count_if(d.begin(), d.end(), [](double x) { return x > 0.5e-3; });
  EXPECT_LE(far, 8);  // of 160 outliers, the ones left are next to the surface
  EXPECT_GE(r.cloud.size(), 7840 - 80);  // at most 1 % of the surface points lost
}

TEST(Cleanup, estimates_outward_normals_when_missing) {
  const TriMesh s = test::ellipsoid(0.02, 0.01, 0.008, 4);
  ScanSimConfig sim;
  sim.points = 5000;
  sim.outlier_fraction = 0;
  sim.normals = false;
  const PointCloud scan = simulate_scan(s, sim);
  Progress progress;
  const CleanupResult r = clean_point_cloud(scan, {}, progress);
  ASSERT_TRUE(r.report.normals_estimated);
  int outward = 0;
  for (Eigen::Index i = 0; i < r.cloud.size(); ++i) outward += r.cloud.N.row(i).dot(r.cloud.P.row(i)) > 0;
  // MST orientation is global: either all outward or all inward; Poisson needs them consistent.
  const double fraction = static_cast<double>(outward) / static_cast<double>(r.cloud.size());
  EXPECT_TRUE(fraction > 0.99 || fraction < 0.01) << fraction;
}

TEST(Cleanup, keeps_given_normals) {
  const TriMesh s = test::sphere(0.01, 3);
  ScanSimConfig sim;
  sim.points = 1000;
  sim.outlier_fraction = 0;
  sim.noise_m = 0;
  CleanupConfig c;
  c.outlier_sigma = 0;
  c.plane_outlier_sigma = 0;
  Progress progress;
  const PointCloud scan = simulate_scan(s, sim);
  const CleanupResult r = clean_point_cloud(scan, c, progress);
  EXPECT_FALSE(r.report.normals_estimated);
  EXPECT_LT((r.cloud.N - scan.N).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Cleanup, grid_simplification_thins_to_one_point_per_cell) {
  ScanSimConfig sim;
  sim.points = 20000;
  sim.outlier_fraction = 0;
  sim.holes = 0;
  const PointCloud scan = simulate_scan(test::sphere(0.01, 4), sim);
  CleanupConfig c;
  c.grid_cell_m = 1e-3;
  Progress progress;
  const CleanupResult r = clean_point_cloud(scan, c, progress);
  // A 10 mm sphere has ~1 300 mm^2 of surface: roughly one point per occupied 1 mm cell.
  EXPECT_GT(r.report.simplified_away, 15000);
  EXPECT_LT(r.cloud.size(), 5000);
  EXPECT_GT(r.cloud.size(), 1000);
  EXPECT_EQ(r.cloud.size() + r.report.simplified_away + r.report.outliers_removed + r.report.plane_outliers_removed, scan.size());
}

TEST(Cleanup, flat_and_tiny_clouds_are_input_errors) {
  Progress progress;
  PointCloud flat;
  flat.P = Eigen::MatrixX3d::Random(100, 3);
  flat.P.col(2).setZero();
  EXPECT_THROW(clean_point_cloud(flat, {}, progress), InputError);
  PointCloud tiny;
  tiny.P = Eigen::MatrixX3d::Random(5, 3);
  EXPECT_THROW(clean_point_cloud(tiny, {}, progress), InputError);
}

}  // namespace
}  // namespace arthro::mesh
