#include "mesh/metrics.h"

#include <gtest/gtest.h>

#include <random>

#include "mesh/internal/self_intersections.h"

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

// Our self-intersection count (own grid, shared-corner shortcuts) against CGAL's on meshes where
// every branch of the test is taken.
TEST(Metrics, self_intersection_count_equals_cgals) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  {
    // A soup of random triangles: many crossings between faces that share no corner.
    TriMesh soup;
    soup.V.resize(600, 3);
    soup.F.resize(200, 3);
    for (int v = 0; v < 600; ++v) soup.V.row(v) << u(rng), u(rng), 0.2 * u(rng);
    for (int f = 0; f < 200; ++f) soup.F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
    const std::int64_t ours = internal::count_self_intersections(soup);
    EXPECT_GT(ours, 100);
    EXPECT_EQ(ours, internal::count_self_intersections_cgal(soup));
  }
  {
    // A closed sphere with some vertices dragged past a neighbour and in or out: pairs that
    // share a corner or an edge cross, and faces far apart on the surface meet.
    TriMesh sphere = test::sphere(1.0, 3);
    EXPECT_EQ(internal::count_self_intersections(sphere), 0);
    for (Eigen::Index f = 0; f < sphere.num_faces(); f += 23) {
      const Eigen::RowVector3d a = sphere.V.row(sphere.F(f, 0)), b = sphere.V.row(sphere.F(f, 1));
      sphere.V.row(sphere.F(f, 0)) = b + 0.6 * (b - a) + 0.3 * (f % 2 ? 1.0 : -1.0) * (b - a).norm() * b.normalized();
    }
    const std::int64_t ours = internal::count_self_intersections(sphere);
    EXPECT_GT(ours, 10);
    EXPECT_EQ(ours, internal::count_self_intersections_cgal(sphere));
  }
  {
    // A fine sphere cut by one large triangle (compared with every face, not through the grid),
    // and a degenerate face (counted once).
    TriMesh m = test::sphere(1.0, 4);
    const Eigen::Index nv = m.num_vertices(), nf = m.num_faces();
    m.V.conservativeResize(nv + 6, 3);
    m.V.row(nv) << -3, -3, 0.1;
    m.V.row(nv + 1) << 3, -3, 0.1;
    m.V.row(nv + 2) << 0, 3, 0.1;
    m.V.row(nv + 3) << 5, 5, 5;
    m.V.row(nv + 4) << 6, 6, 6;
    m.V.row(nv + 5) << 7, 7, 7;
    m.F.conservativeResize(nf + 2, 3);
    m.F.row(nf) << nv, nv + 1, nv + 2;
    m.F.row(nf + 1) << nv + 3, nv + 4, nv + 5;
    const std::int64_t ours = internal::count_self_intersections(m);
    EXPECT_GT(ours, 20);
    EXPECT_EQ(ours, internal::count_self_intersections_cgal(m));
  }
}

TEST(Metrics, faces_that_fold_onto_a_shared_edge_or_corner_intersect) {
  // Two faces on one edge: flat and opposite (a valid fold line) meet only in the edge; flat and
  // on the same side overlap.
  TriMesh m;
  m.V.resize(5, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0, 0.5, 0.5, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 1, 0, 3;
  EXPECT_EQ(internal::count_self_intersections(m), 0);
  m.F << 0, 1, 2, 1, 0, 4;
  EXPECT_EQ(internal::count_self_intersections(m), 1);
  // One corner in common: a face standing through the other meets it beyond the corner; one
  // tilted away from it does not.
  TriMesh c;
  c.V.resize(5, 3);
  c.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0.3, 0.3, -0.5, 0.3, 0.3, 0.5;
  c.F.resize(2, 3);
  c.F << 0, 1, 2, 0, 3, 4;
  EXPECT_EQ(internal::count_self_intersections(c), 1);
  c.V.row(3) << 0.3, 0.3, 0.1;
  EXPECT_EQ(internal::count_self_intersections(c), 0);
  EXPECT_EQ(internal::count_self_intersections_cgal(c), 0);
  // Flat faces on one corner: overlapping angles meet, apart ones (however close) do not.
  c.V.row(3) << 1, 0.5, 0;
  c.V.row(4) << 0.5, 1, 0;
  EXPECT_EQ(internal::count_self_intersections(c), 1);
  c.V.row(3) << -1, 1, 0;
  c.V.row(4) << -1, 1e-9, 0;
  EXPECT_EQ(internal::count_self_intersections(c), 0);
  c.V.row(4) << -1, 0, 0;  // along a's edge from the corner: touching there counts
  EXPECT_EQ(internal::count_self_intersections(c), internal::count_self_intersections_cgal(c));
}

}  // namespace
}  // namespace arthro::mesh
