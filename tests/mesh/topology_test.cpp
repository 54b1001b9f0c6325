#include "mesh/topology.h"

#include <gtest/gtest.h>

#include "support/shapes.h"

namespace arthro::mesh {
namespace {

TEST(Topology, canonical_order_is_the_same_for_any_vertex_and_face_order) {
  const TriMesh m = test::sphere(1.0, 2);
  // The same surface with its vertices reversed, faces reversed and each face rotated.
  TriMesh p;
  const Eigen::Index n = m.num_vertices();
  p.V = m.V.colwise().reverse();
  p.F.resize(m.num_faces(), 3);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Index g = m.num_faces() - 1 - f;
    for (int k = 0; k < 3; ++k) p.F(f, k) = static_cast<int>(n - 1 - m.F(g, (k + static_cast<int>(f)) % 3));
  }
  const TriMesh a = canonical_order(m), b = canonical_order(p);
  EXPECT_EQ(a.V, b.V);
  EXPECT_EQ(a.F, b.F);
  EXPECT_NEAR(signed_volume(a), signed_volume(m), 1e-15);  // orientation kept
  for (Eigen::Index v = 1; v < a.num_vertices(); ++v) EXPECT_LE(a.V(v - 1, 0), a.V(v, 0));
}

TEST(Topology, icosphere_is_a_closed_manifold) {
  const Topology t = topology(test::sphere(1.0, 2));
  EXPECT_TRUE(t.closed_manifold());
  EXPECT_EQ(t.components, 1);
}

TEST(Topology, removing_a_face_leaves_three_boundary_edges) {
  TriMesh m = test::sphere(1.0, 1);
  m.F.conservativeResize(m.F.rows() - 1, 3);
  const Topology t = topology(m);
  EXPECT_EQ(t.boundary_edges, 3);
  EXPECT_FALSE(t.closed_manifold());
}

TEST(Topology, flipped_face_gives_inconsistent_edges) {
  TriMesh m = test::sphere(1.0, 1);
  std::swap(m.F(0, 1), m.F(0, 2));
  EXPECT_EQ(topology(m).inconsistent_edges, 3);
}

TEST(Topology, two_spheres_sharing_one_vertex_make_it_non_manifold) {
  const TriMesh a = test::sphere(1.0, 1);
  TriMesh m;
  m.V.resize(2 * a.V.rows() - 1, 3);
  m.V.topRows(a.V.rows()) = a.V;
  // The second sphere reuses vertex 0 of the first; its own vertex 0 is dropped.
  Eigen::MatrixX3d shifted = a.V.rowwise() + Eigen::RowVector3d(2.0 * a.V(0, 0), 2.0 * a.V(0, 1), 2.0 * a.V(0, 2));
  m.V.bottomRows(a.V.rows() - 1) = shifted.bottomRows(a.V.rows() - 1);
  m.F.resize(2 * a.F.rows(), 3);
  m.F.topRows(a.F.rows()) = a.F;
  for (Eigen::Index f = 0; f < a.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) m.F(a.F.rows() + f, k) = a.F(f, k) == 0 ? 0 : a.F(f, k) + static_cast<int>(a.V.rows()) - 1;
  const Topology t = topology(m);
  EXPECT_EQ(t.non_manifold_vertices, 1);
  EXPECT_EQ(t.components, 2);
}

TEST(Topology, box_volume_and_area_are_exact) {
  const TriMesh b = test::box({0, 0, 0}, {1, 2, 3});
  EXPECT_NEAR(signed_volume(b), 6.0, 1e-12);
  EXPECT_NEAR(surface_area(b), 22.0, 1e-12);
  EXPECT_TRUE(topology(b).closed_manifold());
}

TEST(Topology, unreferenced_vertices_are_removed_in_order_of_use) {
  TriMesh m = test::box({0, 0, 0}, {1, 1, 1});
  m.V.conservativeResize(m.V.rows() + 2, 3);
  m.V.bottomRows(2).setConstant(5.0);
  EXPECT_EQ(topology(m).isolated_vertices, 2);
  const TriMesh clean = remove_unreferenced_vertices(m);
  EXPECT_EQ(clean.num_vertices(), 8);
  EXPECT_NEAR(signed_volume(clean), 1.0, 1e-12);
}

}  // namespace
}  // namespace arthro::mesh
