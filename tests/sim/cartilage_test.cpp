// Shaping a bone's cartilage to its partner: a groove around a cylinder (a surface of revolution
// about the arc's axis) conforms everywhere to the clearance; where the arc's axis is not the
// partner's the distance varies and the groove keeps its constant layer; a groove too tight for
// the thinnest layer is reported (interference) or cut back (cut_bone), one too wide for the
// thickest is left or built up (fill_bone_m); and the axis fit finds
// the cylinder's axis from a tilted, shifted start.
#include "sim/cartilage.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/shapes.h"
#include "mesh/signed_distance.h"

namespace arthro::sim {
namespace {

constexpr double kMm = 1e-3;

struct Scene {
  TriMesh groove;                      // the shaped bone's contact mesh: faces towards the axis
  mesh::SignedDistance partner;        // a cylinder around the groove's axis
  ContactRegion region;
  Scene(double groove_radius_mm, double partner_radius_mm)
      : groove(mesh::trough(groove_radius_mm * kMm, 20 * kMm, 48, 9)), partner(mesh::cylinder(partner_radius_mm * kMm, 30 * kMm, 96, 13)) {
    region.spheres.push_back({Eigen::Vector3d::Zero(), 1.0});  // everything
  }
  ShapedBone bone(const ConformingCartilage& settings, const Eigen::Isometry3d& X_W = Eigen::Isometry3d::Identity()) const {
    ShapedBone b;
    b.contact = &groove;
    b.region = &region;
    b.nominal_m = 0.5 * kMm;
    b.settings = settings;
    b.where = "bones.groove.conforming_cartilage";
    b.X_WB = X_W;
    b.partners.push_back({&partner, 0.3 * kMm, X_W, true});
    b.turns_rad = arc_turns(settings, 0.0, b.where);
    return b;
  }
};

ConformingCartilage settings() {
  ConformingCartilage c;
  c.enabled = true;
  c.clearance_m = 0.1 * kMm;
  c.min_m = 0.2 * kMm;
  c.max_m = 2.0 * kMm;
  c.flexion_lo_rad = 0.0;
  c.flexion_hi_rad = M_PI / 2;
  c.step_rad = M_PI / 36;
  c.congruence_m = 0.05 * kMm;
  return c;
}

double radius(const TriMesh& m, Eigen::Index v) { return std::hypot(m.V(v, 0), m.V(v, 1)); }

TEST(Cartilage, a_groove_around_a_cylinder_conforms_everywhere_to_the_clearance) {
  const Scene scene(12.0, 10.0);
  CartilageReport report;
  const TriMesh shaped = conform_cartilage(scene.bone(settings()), FlexionAxis{}, report);
  ASSERT_GT(report.vertices, 100);
  EXPECT_EQ(report.conforming, report.vertices);
  EXPECT_NEAR(report.area_fraction, 1.0, 1e-12);
  // Each layer is 12 - 10 - 0.3 (the partner's) - 0.1 (clearance) = 1.6 mm thick, so the
  // cartilage surface (the moved vertex less the constant 0.5 mm) is at 10.4 mm.
  EXPECT_NEAR(report.thickness_mean_m, 1.6 * kMm, 0.01 * kMm);
  for (Eigen::Index v = 0; v < shaped.num_vertices(); ++v) EXPECT_NEAR(radius(shaped, v) - 0.5 * kMm, 10.4 * kMm, 0.01 * kMm) << v;
  EXPECT_EQ(report.at_min + report.at_max + report.cut, 0);
  EXPECT_DOUBLE_EQ(report.interference_m, 0.0);
}

TEST(Cartilage, where_the_partner_does_not_turn_under_it_the_layer_stays_constant) {
  // The arc turns about an axis 2 mm beside the cylinder's: the distance from each vertex to
  // the cylinder changes over the arc, so nothing is congruent to within 0.05 mm but the
  // vertices nearest the line through both axes.
  const Scene scene(12.0, 10.0);
  FlexionAxis off;
  off.point = Eigen::Vector3d(2 * kMm, 0, 0);
  CartilageReport report;
  const TriMesh shaped = conform_cartilage(scene.bone(settings()), off, report);
  EXPECT_LT(report.conforming, report.vertices / 4);
  int kept = 0;
  for (Eigen::Index v = 0; v < shaped.num_vertices(); ++v) kept += shaped.V.row(v) == scene.groove.V.row(v);
  EXPECT_EQ(kept, report.vertices - report.conforming);
}

TEST(Cartilage, a_groove_too_tight_for_the_thinnest_layer_is_reported_or_cut_back) {
  // 10.8 - 10 - 0.3 - 0.1 = 0.4 mm of room for a layer of at least 0.6 mm.
  const Scene scene(10.8, 10.0);
  ConformingCartilage c = settings();
  c.min_m = 0.6 * kMm;
  CartilageReport report;
  TriMesh shaped = conform_cartilage(scene.bone(c), FlexionAxis{}, report);
  EXPECT_EQ(report.at_min, report.vertices);
  EXPECT_NEAR(report.interference_m, 0.2 * kMm, 0.01 * kMm);
  EXPECT_NEAR(radius(shaped, 0) - 0.5 * kMm, 10.2 * kMm, 0.01 * kMm);  // the layers overlap by 0.2 mm
  c.cut_bone = true;
  shaped = conform_cartilage(scene.bone(c), FlexionAxis{}, report);
  EXPECT_EQ(report.cut, report.vertices);
  EXPECT_NEAR(report.cut_max_m, 0.2 * kMm, 0.01 * kMm);
  EXPECT_DOUBLE_EQ(report.interference_m, 0.0);
  for (Eigen::Index v = 0; v < shaped.num_vertices(); ++v) EXPECT_NEAR(radius(shaped, v) - 0.5 * kMm, 10.4 * kMm, 0.01 * kMm) << v;
}

TEST(Cartilage, a_groove_too_wide_for_the_thickest_layer_is_left_or_built_up) {
  // 13.5 - 10 - 0.3 - 0.1 = 3.1 mm of room for a layer of at most 2 mm.
  const Scene scene(13.5, 10.0);
  ConformingCartilage c = settings();
  CartilageReport report;
  TriMesh shaped = conform_cartilage(scene.bone(c), FlexionAxis{}, report);
  EXPECT_EQ(report.conforming, 0);
  EXPECT_EQ(report.filled, 0);
  for (Eigen::Index v = 0; v < shaped.num_vertices(); ++v) EXPECT_EQ(shaped.V.row(v), scene.groove.V.row(v)) << v;
  // Building the bone up by at most 1 mm is not enough; by 1.5 mm it is, under a 2 mm layer.
  c.fill_bone_m = 1.0 * kMm;
  conform_cartilage(scene.bone(c), FlexionAxis{}, report);
  EXPECT_EQ(report.conforming, 0);
  c.fill_bone_m = 1.5 * kMm;
  shaped = conform_cartilage(scene.bone(c), FlexionAxis{}, report);
  EXPECT_EQ(report.conforming, report.vertices);
  EXPECT_EQ(report.filled, report.vertices);
  EXPECT_EQ(report.at_max, report.vertices);
  EXPECT_NEAR(report.fill_max_m, 1.1 * kMm, 0.01 * kMm);
  EXPECT_NEAR(report.thickness_max_m, 2.0 * kMm, 1e-12);
  for (Eigen::Index v = 0; v < shaped.num_vertices(); ++v) EXPECT_NEAR(radius(shaped, v) - 0.5 * kMm, 10.4 * kMm, 0.01 * kMm) << v;
  c.fill_bone_m = -1e-3;
  EXPECT_THROW(conform_cartilage(scene.bone(c), FlexionAxis{}, report), InputError);
}

TEST(Cartilage, the_axis_fit_finds_the_partners_axis_from_a_tilted_shifted_start) {
  const Scene scene(12.0, 10.0);
  // Groove and cylinder turned 3 deg about x and moved 1 mm along x: their common axis.
  const Eigen::Isometry3d X = Eigen::Translation3d(1 * kMm, 0, 0) * Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d::UnitX());
  ConformingCartilage c = settings();
  c.congruence_m = 1 * kMm;
  const CartilageAxis fit = fit_flexion_axis({scene.bone(c, X)}, FlexionAxis{});
  EXPECT_EQ(fit.source, CartilageAxis::Source::fitted);
  EXPECT_GT(fit.spread_frame_m, 0.3 * kMm);
  EXPECT_LT(fit.spread_m, 0.02 * kMm);
  EXPECT_NEAR(fit.angle_from_frame_rad, 3 * M_PI / 180, 0.1 * M_PI / 180);
  EXPECT_NEAR(fit.offset_from_centre_m, 1 * kMm, 0.05 * kMm);
  EXPECT_LT(std::acos(std::abs(fit.axis.direction.dot(X.linear().col(2)))), 0.1 * M_PI / 180);
}

TEST(Cartilage, settings_out_of_range_name_their_key) {
  const Scene scene(12.0, 10.0);
  ConformingCartilage c = settings();
  c.max_m = 0.1 * kMm;
  try {
    (void)scene.bone(c);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bones.groove.conforming_cartilage.max_mm"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace arthro::sim
