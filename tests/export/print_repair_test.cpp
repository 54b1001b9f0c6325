// Every defect class of the issue injected into a good solid, repaired back to a printable one;
// and the real defective meshes of tests/data/defective_stl repaired or rejected with a reason.
#include "export/print_repair.h"

#include <gtest/gtest.h>

#include "mesh/mesh_io.h"
#include "mesh/topology.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

namespace arthro::exporter {
namespace {

const TriMesh& good() {
  static const TriMesh m = test::sphere(0.01, 4);
  return m;
}

PrintRepairReport repair(const TriMesh& m, PrintRepairConfig c = {}) {
  Progress progress;
  return repair_for_print(m, c, nullptr, progress);
}

void expect_restored(const PrintRepairReport& r, double volume_tolerance = 0.01) {
  EXPECT_TRUE(r.printable()) << r.check.problems();
  EXPECT_NEAR(r.check.volume_m3 / mesh::signed_volume(good()), 1.0, volume_tolerance);
}

TEST(PrintRepair, a_sound_solid_passes_unchanged) {
  const auto r = repair(good());
  expect_restored(r, 1e-12);
  for (const auto& [k, n] : r.fixes) EXPECT_EQ(n, 0) << k;
  EXPECT_FALSE(r.shape_changed);
  EXPECT_NEAR(r.volume_change_rel, 0, 1e-12);
}

TEST(PrintRepair, flipped_triangles_are_turned_back) {
  TriMesh m = good();
  for (Eigen::Index f = 0; f < m.num_faces(); f += 7) std::swap(m.F(f, 1), m.F(f, 2));
  const auto r = repair(m);
  expect_restored(r, 1e-12);
  EXPECT_EQ(r.fixes.at("faces_reoriented"), (m.num_faces() + 6) / 7);
}

TEST(PrintRepair, holes_and_gaps_are_closed) {
  TriMesh m = good();
  // Drop a cap of faces (a hole) ...
  std::vector<Eigen::Index> keep;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    if (m.V(m.F(f, 0), 2) < 0.0097 || m.V(m.F(f, 1), 2) < 0.0097 || m.V(m.F(f, 2), 2) < 0.0097) keep.push_back(f);
  TriMesh holed;
  holed.V = m.V;
  holed.F.resize(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) holed.F.row(static_cast<Eigen::Index>(i)) = m.F.row(keep[i]);
  holed = mesh::remove_unreferenced_vertices(holed);
  // ... and open a gap: give one face its own, slightly moved, copy of a corner.
  const Eigen::Index nv = holed.num_vertices();
  holed.V.conservativeResize(nv + 1, 3);
  holed.V.row(nv) = holed.V.row(holed.F(holed.num_faces() / 2, 0)) + Eigen::RowVector3d(2e-7, 0, 0);
  holed.F(holed.num_faces() / 2, 0) = static_cast<int>(nv);
  const auto r = repair(holed);
  expect_restored(r);
  EXPECT_EQ(r.fixes.at("holes_filled"), 1);
  EXPECT_EQ(r.fixes.at("vertices_merged"), 1);
}

TEST(PrintRepair, degenerate_and_duplicate_faces_are_removed) {
  TriMesh m = good();
  const Eigen::Index n = m.num_faces();
  m.F.conservativeResize(n + 3, 3);
  m.F.row(n) << m.F(0, 0), m.F(0, 0), m.F(0, 1);  // repeated index
  m.F.row(n + 1) = m.F.row(10);                    // duplicate
  m.F.row(n + 2) << m.F(20, 2), m.F(20, 1), m.F(20, 0);  // duplicate, reversed
  const auto r = repair(m);
  expect_restored(r, 1e-12);
  EXPECT_EQ(r.fixes.at("degenerate_faces_removed"), 1);
  EXPECT_EQ(r.fixes.at("duplicate_faces_removed"), 2);
}

TEST(PrintRepair, a_non_manifold_fin_and_small_debris_are_resolved) {
  TriMesh m = good();
  const Eigen::Index nv = m.num_vertices(), nf = m.num_faces();
  // A fin: a third face on the edge of face 0, pointing out; and a speck far away.
  const TriMesh speck = test::sphere(0.0005, 0);
  m.V.conservativeResize(nv + 1 + speck.num_vertices(), 3);
  m.V.row(nv) = 1.5 * (m.V.row(m.F(0, 0)) + m.V.row(m.F(0, 1))) / 2;
  m.V.bottomRows(speck.num_vertices()) = speck.V.rowwise() + Eigen::RowVector3d(0.05, 0, 0);
  m.F.conservativeResize(nf + 1 + speck.num_faces(), 3);
  m.F.row(nf) << m.F(0, 0), m.F(0, 1), static_cast<int>(nv);
  m.F.bottomRows(speck.num_faces()) = (speck.F.array() + static_cast<int>(nv + 1)).matrix();
  ASSERT_EQ(mesh::topology(m).non_manifold_edges, 1);
  const auto r = repair(m);
  expect_restored(r);
  EXPECT_EQ(r.fixes.at("components_removed"), 2);  // the speck and the split-off fin
}

TEST(PrintRepair, overlapping_shells_are_united_into_one_solid) {
  // Two overlapping spheres as one file ("overlapping surfaces"): joined by a boolean union.
  const TriMesh a = good();
  TriMesh m;
  m.V.resize(2 * a.num_vertices(), 3);
  m.V << a.V, (a.V.rowwise() + Eigen::RowVector3d(0.012, 0.0013, 0.0007));
  m.F.resize(2 * a.num_faces(), 3);
  m.F << a.F, (a.F.array() + static_cast<int>(a.num_vertices())).matrix();
  const auto r = repair(m);
  EXPECT_TRUE(r.printable()) << r.check.problems();
  EXPECT_EQ(r.fixes.at("components_united"), 1);
  EXPECT_EQ(r.check.topology.components, 1);
  // Union volume: two r = 10 mm spheres 12.1 mm apart overlap by a lens of
  // pi (4r + d)(2r - d)^2 / 12; the faceted spheres are 0.6 % smaller.
  const double r0 = 0.01, d = std::sqrt(0.012 * 0.012 + 0.0013 * 0.0013 + 0.0007 * 0.0007);
  const double exact = 2 * 4.0 / 3 * M_PI * r0 * r0 * r0 - M_PI * (4 * r0 + d) * (2 * r0 - d) * (2 * r0 - d) / 12;
  EXPECT_NEAR(r.check.volume_m3 / exact, 1.0, 0.01);
  PrintRepairConfig keep;
  keep.unite_overlapping_components = false;
  EXPECT_FALSE(repair(m, keep).printable());
}

TEST(PrintRepair, a_stray_facet_beside_a_block_is_removed_and_counted) {
  // admesh's remove-unconnected case: a closed block and one unconnected facet. Filling the
  // facet's border makes a two-sided sheet enclosing nothing: debris, removed and counted.
  const TriMesh block = test::box({0, 0, 0}, {0.02, 0.01, 0.01});
  TriMesh m;
  m.V.resize(block.num_vertices() + 3, 3);
  m.V << block.V, Eigen::RowVector3d(0.03, 0, 0), Eigen::RowVector3d(0.04, 0, 0), Eigen::RowVector3d(0.03, 0.01, 0);
  m.F.resize(block.num_faces() + 1, 3);
  const int n = static_cast<int>(block.num_vertices());
  m.F << block.F, Eigen::RowVector3i(n, n + 1, n + 2);
  const auto r = repair(m);
  EXPECT_TRUE(r.printable()) << r.check.problems();
  EXPECT_EQ(r.fixes.at("debris_components_removed"), 1);
  EXPECT_EQ(r.fixes.at("debris_faces_removed"), 2);  // the facet and the face that filled its border
  EXPECT_EQ(r.mesh.num_faces(), block.num_faces());
  EXPECT_NEAR(r.check.volume_m3, 0.02 * 0.01 * 0.01, 1e-15);
  // Kept, the sheet is what the verification refuses.
  PrintRepairConfig keep;
  keep.remove_debris = false;
  const auto kept = repair(m, keep);
  EXPECT_FALSE(kept.printable());
  EXPECT_NE(kept.check.problems().find("enclosing no volume"), std::string::npos) << kept.check.problems();
}

TEST(PrintRepair, a_polygon_soup_is_rejected_with_the_reason) {
  const TriMesh soup = mesh::read_mesh(test::source_path("tests/data/defective_stl/trimesh_soup.stl"), LengthUnit::mm);
  const auto r = repair(soup);
  EXPECT_FALSE(r.printable());
  EXPECT_NE(r.check.problems().find("enclosing no volume"), std::string::npos) << r.check.problems();
}

TEST(PrintRepair, two_bodies_of_inconsistent_orientation_become_one_valid_part) {
  const TriMesh m = mesh::read_mesh(test::source_path("tests/data/defective_stl/trimesh_multibody.stl"), LengthUnit::mm);
  ASSERT_GT(mesh::topology(m).inconsistent_edges, 0);
  const auto r = repair(m);
  EXPECT_TRUE(r.printable()) << r.check.problems();
  EXPECT_EQ(r.check.topology.components, 2);
  EXPECT_GT(r.fixes.at("faces_reoriented"), 0);
}

TEST(PrintRepair, cubes_sharing_an_edge_are_rejected_naming_the_touching_bodies) {
  const TriMesh m = mesh::read_mesh(test::source_path("tests/data/defective_stl/trimesh_shared.STL"), LengthUnit::mm);
  ASSERT_EQ(mesh::topology(m).non_manifold_edges, 1);
  const auto r = repair(m);
  EXPECT_FALSE(r.printable());
  EXPECT_NE(r.check.problems().find("non-manifold"), std::string::npos) << r.check.problems();
}

TEST(PrintRepair, is_deterministic) {
  TriMesh m = good();
  for (Eigen::Index f = 0; f < m.num_faces(); f += 5) std::swap(m.F(f, 1), m.F(f, 2));
  const auto a = repair(m), b = repair(m);
  EXPECT_EQ(a.mesh.V, b.mesh.V);
  EXPECT_EQ(a.mesh.F, b.mesh.F);
}

}  // namespace
}  // namespace arthro::exporter
