#include "mesh/metrics.h"

#include <gtest/gtest.h>

#include "support/shapes.h"

namespace arthro::mesh {
namespace {

TEST(Metrics, concentric_spheres_are_their_radius_difference_apart) {
  const TriMesh inner = test::sphere(0.010, 4), outer = test::sphere(0.0105, 4);
  const SymmetricDistance d = mesh_to_mesh_distance(inner, outer, 20000, 3);
  // Flat facets sit inside the sphere by at most the chord sag; 0.5 mm apart up to that.
  EXPECT_NEAR(d.both.mean_m, 0.5e-3, 0.02e-3);
  EXPECT_LT(d.both.max_m, 0.55e-3);
}

TEST(Metrics, box_quality_and_counts) {
  const MeshMetrics m = mesh_metrics(test::box({0, 0, 0}, {1, 1, 1}));
  EXPECT_EQ(m.faces, 12);
  EXPECT_EQ(m.vertices, 8);
  EXPECT_EQ(m.self_intersections, 0);
  EXPECT_NEAR(m.volume_m3, 1.0, 1e-12);
  EXPECT_NEAR(m.min_angle_rad, 3.14159265358979 / 4, 1e-9);
}

TEST(Metrics, overlapping_boxes_self_intersect) {
  const TriMesh a = test::box({0, 0, 0}, {1, 1, 1}), b = test::box({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5});
  TriMesh both;
  both.V.resize(16, 3);
  both.V << a.V, b.V;
  both.F.resize(24, 3);
  both.F << a.F, (b.F.array() + 8).matrix();
  EXPECT_GT(mesh_metrics(both).self_intersections, 0);
}

TEST(Metrics, percentile_and_max_of_known_distances) {
  std::vector<double> d(1000);
  for (int i = 0; i < 1000; ++i) d[static_cast<std::size_t>(i)] = i;
  const DistanceStats s = distance_stats(d);
  EXPECT_DOUBLE_EQ(s.mean_m, 499.5);
  EXPECT_DOUBLE_EQ(s.max_m, 999.0);
  EXPECT_NEAR(s.p99_m, 989.0, 1.0);
}

TEST(Metrics, surface_samples_are_seeded) {
  const TriMesh s = test::sphere(1.0, 2);
  EXPECT_EQ(sample_surface(s, 100, 5), sample_surface(s, 100, 5));
  EXPECT_NE(sample_surface(s, 100, 5), sample_surface(s, 100, 6));
}

}  // namespace
}  // namespace arthro::mesh
