// The joint model end to end: an ideal hinge (a spool in a matching groove) measured by the
// analysis, and the guards (interpenetration, dislocation). The sample elbow from its spec file:
// tests/pipeline/elbow_sample_test.cpp.
#include "sim/joint.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "mesh/mesh_io.h"
#include "sim/joint_analysis.h"
#include "sim/protocol.h"
#include "support/ideal_hinge.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

namespace arthro::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

using test::hinge_spec;

TEST(IdealHinge, cor_stays_fixed_and_varus_valgus_stays_zero) {
  test::TempDir dir;
  Progress progress;
  const Joint joint = build_joint(hinge_spec(dir), progress);
  const std::vector<sim::Run> runs = run_protocol(joint, Protocol::flexion_passive, progress);
  const JointReport r = analyze_joint(joint_meta(joint, Protocol::flexion_passive), runs, AnalysisOptions{});
  EXPECT_GT(r.rom.flexion_rad, 85 * kDeg);
  EXPECT_LT(r.valgus_range_rad, 0.1 * kDeg);
  ASSERT_EQ(r.cor.size(), 4u);
  // The finite-displacement methods hold the target (0.1 mm). The four-point circle of a marker
  // 250 mm out and the velocity method amplify the spool's micro-bumps over the facets (shell
  // spheres on 128 vertices rolling over a 96-facet groove): their bounds say by how much.
  const double bound_m[4] = {3e-3, 1e-3, 1e-4, 1e-4};  // four_point, velocity, window_fit, helical_axis
  for (std::size_t k = 0; k < r.cor.size(); ++k) {
    SCOPED_TRACE(r.cor[k].method);
    ASSERT_GT(r.cor[k].points.size(), 20u);
    EXPECT_LT(r.cor_range[k].range_sagittal_m, bound_m[k]);
    std::printf("ideal hinge COR %-12s range %.4f mm (%zu points)\n", r.cor[k].method.c_str(), r.cor_range[k].range_sagittal_m * 1e3, r.cor[k].points.size());
  }
  std::printf("ideal hinge valgus-varus range %.4f deg\n", r.valgus_range_rad / kDeg);
  // The axis is the spool's: the helical-axis COR sits on it (the groove frame's origin).
  for (const auto& p : r.cor[3].points) EXPECT_LT(p.p_A.head<2>().norm(), 1e-4);
}

// A tendon over a pulley: a drum of radius 10 mm on the groove's body, coaxial with the spool
// (beyond its end). A muscle chain from a fixed origin to one side lies over the drum's top
// and inserts on an arm of the spool at the drum's surface: turning the spool winds the tendon
// off the drum at the radius it lies on (10 mm + 0.5 mm node radius), its moment arm.
TEST(IdealHinge, tendon_over_a_pulley_has_the_pulley_radius_as_moment_arm) {
  test::TempDir dir;
  JointSpec spec = hinge_spec(dir);
  TriMesh drum = test::cylinder(0.010, 0.005, 256, 3);
  drum.V.col(2).array() += 0.03;
  const TriMesh groove = test::trough(0.0105, 0.025, 96, 11);
  TriMesh both;
  both.V.resize(groove.num_vertices() + drum.num_vertices(), 3);
  both.V << groove.V, drum.V;
  both.F.resize(groove.num_faces() + drum.num_faces(), 3);
  both.F << groove.F, (drum.F.array() + static_cast<int>(groove.num_vertices())).matrix();
  mesh::write_mesh(dir / "groove_drum.stl", both);
  spec.anatomy.bones[0].mesh_file = dir / "groove_drum.stl";
  spec.passive.max_flexion_rad = 80 * kDeg;
  spec.passive.min_flexion_rad = 60 * kDeg;  // the moment arm is measured on the way up
  spec.muscle_tone = 1.0;
  TissueSpec t;
  t.name = "tendon";
  t.kind = TissueKind::muscle;
  const double lie = 0.0105;  // radius the chain lies on
  const double z = 0.03;
  t.origin = {"groove", {-0.04, lie, z}};
  t.insertion = {"spool", {lie, 0, z}};
  t.via = {{"groove", {-0.004, lie, z}}, {"groove", {0.004, lie, z}}, {"groove", {lie * std::cos(M_PI / 4), lie * std::sin(M_PI / 4), z}}};
  t.stiffness_N_per_m = 500;
  t.reference_strain = 0.0;
  t.segments = 12;
  t.node_radius_m = 0.0005;
  t.node_mass_kg = 0.01;
  t.node_damping = 0.9;
  t.max_isometric_force_N = 5;
  spec.anatomy.tissues = {t};
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  const auto runs = run_protocol(joint, Protocol::flexion_passive, progress);
  const JointReport r = analyze_joint(joint_meta(joint, Protocol::flexion_passive), runs, AnalysisOptions{});
  ASSERT_EQ(r.moment_arms.size(), 1u);
  const MomentArmCurve& c = r.moment_arms[0];
  // The 12-segment chain's nodes step over the drum, so the local slope varies by about 1 mm;
  // its mean holds the radius (the free span's sag under gravity takes a few per cent off).
  double sum = 0;
  int checked = 0;
  for (std::size_t k = 0; k < c.flexion.size(); ++k)
    if (c.flexion[k] > 20 * kDeg && c.flexion[k] < 60 * kDeg) {
      EXPECT_NEAR(c.excursion_m[k], lie, 0.0015) << "at " << c.flexion[k] / kDeg << " deg";
      sum += c.excursion_m[k];
      ++checked;
    }
  ASSERT_GT(checked, 30);
  EXPECT_NEAR(sum / checked, lie, 0.0006);
  std::printf("tendon over a %.1f mm pulley: mean excursion moment arm %.2f mm over 20-60 deg\n", lie * 1e3, sum / checked * 1e3);
}

// A short sweep of the hinge (to 20 deg), from a fresh build each time.




// An attachment marked on_axis goes to the point of the flexion axis nearest to it: here, no
// cartilage being shaped, the groove frame's Z through the joint centre (its origin). The build
// reports how far it moved, and its spec keeps the point unmarked; a second placement moves
// nothing.
TEST(IdealHinge, an_attachment_on_the_axis_goes_to_the_axis_nearest_point) {
  test::TempDir dir;
  JointSpec spec = hinge_spec(dir);
  TissueSpec band;
  band.name = "collateral";
  band.origin = {"groove", {0.003, -0.004, 0.012}, true};
  band.insertion = {"spool", {0.0, -0.02, 0.012}};
  band.stiffness_N_per_m = 1000;
  spec.anatomy.tissues.push_back(band);
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  ASSERT_EQ(joint.axis_attachments.size(), 1u);
  EXPECT_EQ(joint.axis_attachments[0].where, "ligaments.collateral.origin");
  EXPECT_NEAR(joint.axis_attachments[0].moved_m, 0.005, 1e-12);
  const Tissue& t = joint.model.tissues.back();
  EXPECT_LT((t.origin.p_B - Eigen::Vector3d(0, 0, 0.012)).norm(), 1e-12);
  EXPECT_LT((t.insertion.p_B - band.insertion.p_B).norm(), 1e-15);  // not marked: as given
  EXPECT_FALSE(joint.spec.anatomy.tissues.back().origin.on_axis);
  EXPECT_LT((joint.spec.anatomy.tissues.back().origin.p_B - t.origin.p_B).norm(), 1e-15);
  JointSpec again = joint.spec;
  EXPECT_TRUE(place_on_axis(again, FlexionAxis{}).empty());
  // An unknown bone is named.
  spec.anatomy.tissues.back().origin.bone = "scapula";
  try {
    place_on_axis(spec, FlexionAxis{});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ligaments.collateral.origin"), std::string::npos) << e.what();
  }
}

TEST(IdealHinge, a_missing_landmark_is_named) {
  test::TempDir dir;
  Progress progress;
  JointSpec spec = hinge_spec(dir);
  spec.anatomy.bones[1].landmarks_B.erase("ulnar_styloid");
  try {
    build_joint(spec, progress);
    FAIL() << "a missing landmark must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ulnar_styloid"), std::string::npos) << e.what();
  }
}

TEST(IdealHinge, a_joint_pulled_apart_ends_in_a_dislocation_error) {
  test::TempDir dir;
  JointSpec spec = hinge_spec(dir);
  spec.gravity_W = Eigen::Vector3d(0, 9.81, 0);  // pulls the spool out of its groove
  spec.anatomy.roles.max_displacement_m = 0.005;
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  try {
    run_protocol(joint, Protocol::settle, progress);
    FAIL() << "the spool left the groove without an error";
  } catch (const ProcessError& e) {
    EXPECT_NE(std::string(e.what()).find("dislocated"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("spool"), std::string::npos) << e.what();
  }
}

// A sphere 23 cm away is not over a point, whatever cell it hashes to: these two cells shared the
// grid's hash key, and a point with no sphere near it read as a 23 cm valley (the second
// patient's ulna reported one of 24 mm).
TEST(ShellFidelity, a_far_sphere_in_a_cell_with_the_same_hash_is_not_over_the_point) {
  const double r = 0.0015, cell = 2 * r;
  const Eigen::Vector3d p = cell * Eigen::Vector3d(-39.5, -0.5, 39.5), c = cell * Eigen::Vector3d(-39.5, 1.5, -38.5);
  Eigen::MatrixX3d points(1, 3), normals(1, 3), centres(1, 3);
  points.row(0) = p.transpose();
  normals.row(0) = (p - c).normalized().transpose();  // the far sphere right on the normal line
  centres.row(0) = c.transpose();
  const ShellFidelity f = shell_fidelity(points, normals, centres, r, r);
  EXPECT_EQ(f.uncovered_fraction, 1.0);
  EXPECT_EQ(f.deepest_valley_m, 0.0);
}

// Spheres of radius r on a square grid of spacing s in the plane z = 0 standing for a layer r
// thick: exact over a centre, a valley of r - sqrt(r^2 - s^2 / 2) at a cell's centre, and
// points no sphere lies over once s / sqrt(2) exceeds r.
TEST(ShellFidelity, a_grid_of_spheres_on_a_plane_has_its_analytic_valleys) {
  const double r = 0.0015;
  for (const double s : {0.002, 0.0025}) {
    Eigen::MatrixX3d centres(0, 3), points(0, 3), normals(0, 3);
    for (int i = -3; i <= 3; ++i)
      for (int j = -3; j <= 3; ++j) {
        centres.conservativeResize(centres.rows() + 1, 3);
        centres.row(centres.rows() - 1) << i * s, j * s, 0.0;
      }
    // Points over the middle cells: a 21 x 21 grid over [-s, s]^2, cell centres included.
    for (int i = -10; i <= 10; ++i)
      for (int j = -10; j <= 10; ++j) {
        points.conservativeResize(points.rows() + 1, 3);
        points.row(points.rows() - 1) << i * s / 10, j * s / 10, 0.0;
        normals.conservativeResize(normals.rows() + 1, 3);
        normals.row(normals.rows() - 1) << 0.0, 0.0, 1.0;
      }
    const ShellFidelity f = shell_fidelity(points, normals, centres, r, r);
    EXPECT_EQ(f.points, 441);
    EXPECT_NEAR(f.highest_bump_m, 0.0, 1e-12);
    if (s / std::sqrt(2.0) < r) {
      EXPECT_EQ(f.uncovered_fraction, 0.0);
      EXPECT_NEAR(f.deepest_valley_m, r - std::sqrt(r * r - s * s / 2), 1e-12);
      EXPECT_NEAR(f.max_abs_m, f.deepest_valley_m, 1e-12);
    } else {
      EXPECT_GT(f.uncovered_fraction, 0.0);
      EXPECT_LT(f.deepest_valley_m, r);
    }
    EXPECT_LE(f.p99_abs_m, f.max_abs_m);
    EXPECT_GT(f.mean_abs_m, 0.0);
  }
}


}  // namespace
}  // namespace arthro::sim
