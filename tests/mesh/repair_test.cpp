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
  EXPECT_EQ(r.fixes.at("orientation_reversed"), 1);
  EXPECT_GT(signed_volume(r.mesh), 0);
}

TEST(Repair, reports_every_fix_key_even_when_nothing_was_wrong) {
  Progress progress;
  const RepairResult r = repair_mesh(test::sphere(0.01, 2), {}, progress);
  for (const auto& [key, count] : r.fixes) EXPECT_EQ(count, 0) << key;
  EXPECT_EQ(r.fixes.size(), 7u);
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
