#include "mesh/repair.h"

#include <gtest/gtest.h>

#include "mesh/mesh_io.h"
#include "mesh/metrics.h"
#include "mesh/topology.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

namespace arthro::mesh {
namespace {

// Removes the faces whose centroid lies within `radius` of `centre`.
TriMesh punch_hole(const TriMesh& m, const Eigen::Vector3d& centre, double radius) {
  std::vector<int> keep;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d c = (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))).transpose() / 3.0;
    if ((c - centre).norm() > radius) keep.push_back(static_cast<int>(f));
  }
  TriMesh out;
  out.V = m.V;
  out.F.resize(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) out.F.row(static_cast<Eigen::Index>(i)) = m.F.row(keep[i]);
  return remove_unreferenced_vertices(out);
}

TEST(Repair, fills_a_hole_on_the_true_shape) {
  const TriMesh sphere = test::sphere(0.01, 4);
  const TriMesh holed = punch_hole(sphere, {0, 0, 0.01}, 0.003);
  ASSERT_GT(topology(holed).boundary_edges, 10);
  Progress progress;
  const RepairResult r = repair_mesh(holed, {}, progress);
  EXPECT_TRUE(topology(r.mesh).closed_manifold());
  EXPECT_EQ(r.fixes.at("holes_filled"), 1);
  EXPECT_GT(r.fixes.at("hole_faces_added"), 0);
  // Faired, the patch continues the sphere: far closer than the flat cap (sag ~0.45 mm).
  EXPECT_LT(distance_stats(point_to_mesh_distances(r.mesh.V, sphere)).max_m, 0.15e-3);
}

TEST(Repair, keeps_the_largest_component_and_counts_the_rest) {
  const TriMesh big = test::sphere(0.01, 3), small = test::sphere(0.001, 1);
  TriMesh both;
  both.V.resize(big.V.rows() + small.V.rows(), 3);
  both.V << big.V, (small.V.rowwise() + Eigen::RowVector3d(0.05, 0, 0));
  both.F.resize(big.F.rows() + small.F.rows(), 3);
  both.F << big.F, (small.F.array() + static_cast<int>(big.V.rows())).matrix();
  Progress progress;
  const RepairResult r = repair_mesh(both, {}, progress);
  EXPECT_EQ(r.fixes.at("components_removed"), 1);
  EXPECT_EQ(r.mesh.num_faces(), big.num_faces());
}

TEST(Repair, keeps_every_component_above_the_size_fraction) {
  const TriMesh big = test::sphere(0.01, 3), mid = test::sphere(0.005, 2), tiny = test::sphere(0.001, 0);
  TriMesh all;
  all.V.resize(big.V.rows() + mid.V.rows() + tiny.V.rows(), 3);
  all.V << big.V, (mid.V.rowwise() + Eigen::RowVector3d(0.05, 0, 0)), (tiny.V.rowwise() + Eigen::RowVector3d(-0.05, 0, 0));
  all.F.resize(big.F.rows() + mid.F.rows() + tiny.F.rows(), 3);
  all.F << big.F, (mid.F.array() + static_cast<int>(big.V.rows())).matrix(),
      (tiny.F.array() + static_cast<int>(big.V.rows() + mid.V.rows())).matrix();
  RepairConfig c;
  c.keep_largest_component = false;
  c.min_component_fraction = 0.1;  // mid has 320 of big's 1280 faces; tiny has 20
  Progress progress;
  const RepairResult r = repair_mesh(all, c, progress);
  EXPECT_EQ(r.fixes.at("components_removed"), 1);
  EXPECT_EQ(r.mesh.num_faces(), big.num_faces() + mid.num_faces());
}

TEST(Repair, reverses_an_inward_mesh) {
  TriMesh m = test::sphere(0.01, 2);
  m.F.col(1).swap(m.F.col(2));
  ASSERT_LT(signed_volume(m), 0);
  Progress progress;
  const RepairResult r = repair_mesh(m, {}, progress);
  EXPECT_EQ(r.fixes.at("faces_reoriented"), r.mesh.num_faces());
  EXPECT_GT(signed_volume(r.mesh), 0);
}

// Every corner of every face its own vertex, each moved by up to 0.4 um: a triangle soup.
TriMesh jittered_soup(const TriMesh& m) {
  TriMesh soup;
  soup.V.resize(3 * m.num_faces(), 3);
  soup.F.resize(m.num_faces(), 3);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Index v = 3 * f + k;
      soup.V.row(v) = m.V.row(m.F(f, k)) + 0.4e-6 * Eigen::RowVector3d(std::sin(v * 1.3), std::cos(v * 0.7), std::sin(v * 2.1));
      soup.F(f, k) = static_cast<int>(v);
    }
  return soup;
}

TEST(Repair, merges_a_jittered_soup_back_into_the_closed_solid) {
  const TriMesh sphere = test::sphere(0.01, 3);
  RepairConfig c;
  c.merge_tolerance_m = 2e-6;
  Progress progress;
  const RepairResult r = repair_mesh(jittered_soup(sphere), c, progress);
  EXPECT_EQ(r.fixes.at("vertices_merged"), 3 * sphere.num_faces() - sphere.num_vertices());
  EXPECT_TRUE(topology(r.mesh).closed_manifold());
  EXPECT_EQ(r.mesh.num_faces(), sphere.num_faces());
}

TEST(Repair, removes_duplicate_faces_in_either_orientation) {
  TriMesh m = test::sphere(0.01, 2);
  const Eigen::Index n = m.num_faces();
  m.F.conservativeResize(n + 2, 3);
  m.F.row(n) = m.F.row(0);
  m.F.row(n + 1) << m.F(5, 0), m.F(5, 2), m.F(5, 1);
  Progress progress;
  const RepairResult r = repair_mesh(m, {}, progress);
  EXPECT_EQ(r.fixes.at("duplicate_faces_removed"), 2);
  EXPECT_TRUE(topology(r.mesh).closed_manifold());
  EXPECT_EQ(r.mesh.num_faces(), n);
}

TEST(Repair, stitches_a_seam_of_duplicated_vertices) {
  // A box whose top face has its own copies of the four top corners: a closed surface with
  // an open seam until the borders are stitched.
  const TriMesh box = test::box({0, 0, 0}, {0.01, 0.02, 0.03});
  TriMesh m = box;
  const Eigen::Index nv = m.num_vertices();
  m.V.conservativeResize(2 * nv, 3);
  m.V.bottomRows(nv) = box.V;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    bool top = true;
    for (int k = 0; k < 3; ++k) top = top && box.V(box.F(f, k), 2) > 0.0299;
    if (top) m.F.row(f).array() += static_cast<int>(nv);
  }
  m = remove_unreferenced_vertices(m);
  ASSERT_GT(topology(m).boundary_edges, 0);
  Progress progress;
  const RepairResult r = repair_mesh(m, {}, progress);
  EXPECT_GT(r.fixes.at("borders_stitched"), 0);
  EXPECT_EQ(r.fixes.at("holes_filled"), 0);
  EXPECT_TRUE(topology(r.mesh).closed_manifold());
}

TEST(Repair, reports_every_fix_key_even_when_nothing_was_wrong) {
  Progress progress;
  const RepairResult r = repair_mesh(test::sphere(0.01, 2), {}, progress);
  for (const auto& [key, count] : r.fixes) EXPECT_EQ(count, 0) << key;
  EXPECT_EQ(r.fixes.size(), 13u);
}

TEST(Repair, the_arm26_humerus_becomes_a_closed_solid) {
  // Regression: the OpenSim humerus has holes, non-manifold edges and 102 self-intersecting
  // face pairs; the sample's ground truth depends on repairing it.
  const TriMesh h = read_mesh(test::source_path("samples/elbow/bones/arm_r_humerus.vtp"), LengthUnit::m);
  Progress progress;
  const RepairResult r = repair_mesh(h, {}, progress);
  const MeshMetrics m = mesh_metrics(r.mesh);
  EXPECT_TRUE(m.topology.closed_manifold());
  EXPECT_EQ(m.self_intersections, 0);
  EXPECT_GT(r.fixes.at("self_intersections_removed"), 0);
}

}  // namespace
}  // namespace arthro::mesh
