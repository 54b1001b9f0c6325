#include "mesh/scan_sim.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/metrics.h"
#include "support/shapes.h"

namespace arthro::mesh {
namespace {

TEST(ScanSim, same_seed_same_cloud_other_seed_other_cloud) {
  const TriMesh s = test::sphere(0.01, 3);
  ScanSimConfig c;
  c.points = 2000;
  const PointCloud a = simulate_scan(s, c), b = simulate_scan(s, c);
  EXPECT_EQ(a.P, b.P);
  c.seed = 2;
  EXPECT_NE(simulate_scan(s, c).P, a.P);
}

TEST(ScanSim, noise_has_the_requested_spread) {
  const TriMesh s = test::sphere(0.01, 5);
  ScanSimConfig c;
  c.points = 20000;
  c.outlier_fraction = 0;
  c.holes = 0;
  c.noise_m = 0.1e-3;
  const PointCloud p = simulate_scan(s, c);
  const auto d = point_to_mesh_distances(p.P, s);
  // The distance to the surface is |normal component| of 3D noise: mean sigma*sqrt(2/pi).
  EXPECT_NEAR(distance_stats(d).mean_m, 0.1e-3 * std::sqrt(2.0 / 3.14159265358979), 0.005e-3);
}

TEST(ScanSim, outliers_and_holes_as_configured) {
  const TriMesh s = test::sphere(0.01, 4);
  ScanSimConfig c;
  c.points = 10000;
  c.noise_m = 0;
  c.outlier_fraction = 0.05;
  c.holes = 2;
  c.hole_radius_m = 2e-3;
  const PointCloud p = simulate_scan(s, c);
  ASSERT_EQ(p.size(), 10000);
  const auto d = point_to_mesh_distances(p.P, s);
  const auto off = std::count_if(d.begin(), d.end(), [](double x) { return x > 1e-9; });
  EXPECT_NEAR(static_cast<double>(off), 500.0, 10.0);  // the outliers (few land on the surface)
  ASSERT_TRUE(p.has_normals());
}

TEST(ScanSim, rejects_absurd_parameters) {
  const TriMesh s = test::sphere(0.01, 2);
  ScanSimConfig c;
  c.outlier_fraction = 0.9;
  EXPECT_THROW(simulate_scan(s, c), InputError);
  c = {};
  c.holes = 50;
  c.hole_radius_m = 1.0;  // covers everything
  EXPECT_THROW(simulate_scan(s, c), InputError);
}

}  // namespace
}  // namespace arthro::mesh
