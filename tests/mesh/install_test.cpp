#include "mesh/implant/install.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/error.h"
#include "mesh/metrics.h"
#include "mesh/mesh_io.h"
#include "mesh/topology.h"

namespace arthro::mesh::implant {
namespace {

Placement sample_humerus_placement() {
  return placement_from_axes({0.0045, -0.289, -0.0123}, {0.032, 0.0016, 0.999}, {-0.017, 0.9999, -0.001}, {0.9995, 0.0, -0.033});
}

TEST(Install, placement_of_a_right_arm_mirrors_and_keeps_meshes_outward) {
  const Placement p = sample_humerus_placement();
  EXPECT_TRUE(p.mirrored());
  const Family& f = family("distal_humerus");
  const TriMesh placed = place(f.make(default_values(f), {1e-3}), p);
  EXPECT_GT(signed_volume(placed), 0);
  const Eigen::Vector3d q(0.01, -0.02, 0.003);
  EXPECT_NEAR((p.to_family(p.to_bone(q)) - q).norm(), 0, 1e-15);
}

TEST(Install, implanted_sample_humerus_is_a_closed_solid_with_the_implant_surface) {
  const TriMesh bone = read_mesh(ARTHRO_SOURCE_DIR "/samples/elbow/truth/humerus_truth.stl", LengthUnit::mm);
  const Family& f = family("distal_humerus");
  std::vector<double> v = default_values(f);
  v[static_cast<std::size_t>(parameter_index(f, "axis_offset_x_mm"))] = 2.9;
  const Installation inst = install(bone, "humerus", f, v, sample_humerus_placement(), {1e-3});
  const MeshMetrics m = mesh_metrics(inst.bone, true);
  EXPECT_TRUE(m.topology.closed_manifold());
  EXPECT_EQ(m.self_intersections, 0);
  EXPECT_GT(inst.resected_volume_m3, 1e-6);
  // The articular surface of the implanted bone is the implant's: its articular vertices lie on it.
  const Placement p = sample_humerus_placement();
  std::vector<Eigen::Vector3d> articular;
  for (Eigen::Index i = 0; i < inst.implant.num_vertices(); ++i) {
    const Eigen::Vector3d q = inst.implant.V.row(i).transpose();
    if (f.articular_distance(v, p.to_family(q)) < 1e-7) articular.push_back(q);
  }
  ASSERT_GT(articular.size(), 500u);
  Eigen::MatrixX3d pts(static_cast<Eigen::Index>(articular.size()), 3);
  for (std::size_t i = 0; i < articular.size(); ++i) pts.row(static_cast<Eigen::Index>(i)) = articular[i].transpose();
  const std::vector<double> d = point_to_mesh_distances(pts, inst.bone);
  int on = 0;
  for (double x : d) on += x < 1e-6;
  EXPECT_GT(on, static_cast<int>(0.9 * articular.size()));
  // Deterministic.
  const Installation again = install(bone, "humerus", f, v, sample_humerus_placement(), {1e-3});
  EXPECT_EQ(again.bone.V, inst.bone.V);
  EXPECT_EQ(again.bone.F, inst.bone.F);
}

// The placement `arthro optimize samples/elbow/study.yaml` computes (its columns as printed).
Placement sample_study_placement() {
  return placement_from_axes({0.0045000000000000005, -0.28899999999999998, -0.0123},
                             {0.032609032762891711, 0.0016304516381444058, 0.99946685418263082},
                             {-0.016993408772938104, 0.9998550219315101, -0.0010766506467742825},
                             {0.99932370883540245, 0.016949240271913114, -0.032632012099477921});
}

double farthest(const TriMesh& from, const TriMesh& to) {
  double worst = 0;
  for (const double d : point_to_mesh_distances(from.V, to)) worst = std::max(worst, d);
  return worst;
}

TEST(Install, a_region_installer_gives_the_surface_of_an_install_on_the_whole_bone) {
  const auto bone = std::make_shared<const TriMesh>(read_mesh(ARTHRO_SOURCE_DIR "/samples/elbow/truth/humerus_truth.stl", LengthUnit::mm));
  const Family& f = family("distal_humerus");
  const std::vector<double> start = default_values(f);
  const Region box = reach(f, start, sample_study_placement(), {1e-3}, 8e-3);
  const RegionInstaller region(bone, "humerus", box.lo_B, box.hi_B);
  ASSERT_EQ(region.region_problem(), "");
  EXPECT_LT(region.inside_faces(), bone->num_faces() / 2);  // the booleans see under half the bone
  std::vector<double> moved = start;
  moved[static_cast<std::size_t>(parameter_index(f, "axis_offset_y_mm"))] = 1.5;
  moved[static_cast<std::size_t>(parameter_index(f, "axis_varus_valgus_deg"))] = 4;
  // The sample study's fitted start (`arthro optimize samples/elbow/study.yaml`): its booleans
  // leave two vertices at one rounded position, which the join must keep apart.
  std::vector<double> fitted = start;
  for (const auto& [name, value] : std::vector<std::pair<std::string, double>>{{"articular_arc_deg", 239.2738864835165},
                                                                               {"axis_internal_external_deg", 3.1329059841592866},
                                                                               {"axis_offset_x_mm", 2.260189588359241},
                                                                               {"axis_offset_y_mm", 0.29403843684016895},
                                                                               {"axis_offset_z_mm", 0.04871881530121769},
                                                                               {"axis_varus_valgus_deg", 0.7714902628227982},
                                                                               {"capitellar_width_mm", 18.634181560777993},
                                                                               {"capitellum_sagittal_radius_mm", 11.296476681658458},
                                                                               {"capitellum_transverse_radius_mm", 15.94771403890319},
                                                                               {"lateral_ridge_radius_mm", 9.882005479293152},
                                                                               {"medial_ridge_radius_mm", 11.892038917990384},
                                                                               {"thickness_mm", 3.129334271681992},
                                                                               {"trochlear_sulcus_radius_mm", 9.882005476141082},
                                                                               {"trochlear_width_mm", 26.704135222756463}})
    fitted[static_cast<std::size_t>(parameter_index(f, name))] = value;
  for (const std::vector<double>& v : {start, moved, fitted}) {
    const Installation local = region.install(f, v, sample_study_placement(), {1e-3});
    const Installation whole = install(*bone, "humerus", f, v, sample_study_placement(), {1e-3});
    EXPECT_TRUE(local.in_region);
    EXPECT_FALSE(whole.in_region);
    const MeshMetrics m = mesh_metrics(local.bone, true);
    EXPECT_TRUE(m.topology.closed_manifold());
    EXPECT_EQ(m.topology.components, 1);
    // As many crossing face pairs as on the whole bone (the fitted start leaves 6 there too:
    // corefinement with rounded constructions, today as before).
    EXPECT_EQ(m.self_intersections, count_self_intersections(whole.bone));
    // The same solid: the same volumes, each surface's vertices on the other surface.
    EXPECT_NEAR(signed_volume(local.bone), signed_volume(whole.bone), 1e-12 * signed_volume(whole.bone));
    EXPECT_NEAR(local.resected_volume_m3, whole.resected_volume_m3, 1e-9 * whole.resected_volume_m3);
    EXPECT_LT(farthest(local.bone, whole.bone), 1e-9);
    EXPECT_LT(farthest(whole.bone, local.bone), 1e-9);
    const Installation again = region.install(f, v, sample_study_placement(), {1e-3});
    EXPECT_EQ(again.bone.V, local.bone.V);
    EXPECT_EQ(again.bone.F, local.bone.F);
  }
}

TEST(Install, an_implant_reaching_past_the_region_is_installed_on_the_whole_bone) {
  const auto bone = std::make_shared<const TriMesh>(read_mesh(ARTHRO_SOURCE_DIR "/samples/elbow/truth/humerus_truth.stl", LengthUnit::mm));
  const Family& f = family("distal_humerus");
  std::vector<double> v = default_values(f);
  const Region box = reach(f, v, sample_humerus_placement(), {1e-3}, 1e-3);
  const RegionInstaller region(bone, "humerus", box.lo_B, box.hi_B);
  v[static_cast<std::size_t>(parameter_index(f, "axis_offset_y_mm"))] = 2.0;  // 2 mm proximal: past the box's 1 mm
  const Installation local = region.install(f, v, sample_humerus_placement(), {1e-3});
  const Installation whole = install(*bone, "humerus", f, v, sample_humerus_placement(), {1e-3});
  EXPECT_FALSE(local.in_region);
  EXPECT_EQ(local.bone.V, whole.bone.V);
  EXPECT_EQ(local.bone.F, whole.bone.F);
}

TEST(Install, a_region_that_misses_the_bone_is_refused) {
  const auto bone = std::make_shared<const TriMesh>(read_mesh(ARTHRO_SOURCE_DIR "/samples/elbow/truth/humerus_truth.stl", LengthUnit::mm));
  EXPECT_THROW(RegionInstaller(bone, "humerus", {1, 1, 1}, {1.01, 1.01, 1.01}), ProcessError);
  EXPECT_THROW(RegionInstaller(bone, "humerus", {0, 0, 0}, {0, 1, 1}), InputError);
}

TEST(Install, a_bone_that_is_not_closed_is_refused) {
  TriMesh open;
  open.V = (Eigen::MatrixX3d(3, 3) << 0, 0, 0, 0.01, 0, 0, 0, 0.01, 0).finished();
  open.F = (Eigen::MatrixX3i(1, 3) << 0, 1, 2).finished();
  const Family& f = family("distal_humerus");
  EXPECT_THROW(install(open, "humerus", f, default_values(f), sample_humerus_placement()), ProcessError);
}

}  // namespace
}  // namespace arthro::mesh::implant
