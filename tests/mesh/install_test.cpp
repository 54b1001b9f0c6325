#include "mesh/implant/install.h"

#include <gtest/gtest.h>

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

TEST(Install, a_bone_that_is_not_closed_is_refused) {
  TriMesh open;
  open.V = (Eigen::MatrixX3d(3, 3) << 0, 0, 0, 0.01, 0, 0, 0, 0.01, 0).finished();
  open.F = (Eigen::MatrixX3i(1, 3) << 0, 1, 2).finished();
  const Family& f = family("distal_humerus");
  EXPECT_THROW(install(open, "humerus", f, default_values(f), sample_humerus_placement()), ProcessError);
}

}  // namespace
}  // namespace arthro::mesh::implant
