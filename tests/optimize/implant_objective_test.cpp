// The implant objective's pieces that need no simulation: the COR path distance against paths
// whose distance is known, and the cost terms of a measure against the native one.
#include "optimize/implant_objective.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "mesh/implant/family.h"
#include "support/ideal_hinge.h"
#include "support/temp_dir.h"

namespace arthro::optimize {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A path sampled every 2 deg over [lo, hi] deg: p(flexion) for each sample.
void path(double lo, double hi, const std::function<Eigen::Vector3d(double)>& p, std::vector<double>& f, std::vector<Eigen::Vector3d>& x) {
  for (double d = lo; d <= hi + 1e-9; d += 2.0) {
    f.push_back(d * kDeg);
    x.push_back(p(d * kDeg));
  }
}

TEST(CorPathRms, a_constant_offset_is_its_length_and_a_path_against_itself_zero) {
  std::vector<double> fa, fb;
  std::vector<Eigen::Vector3d> a, b;
  auto arc = [](double t) { return Eigen::Vector3d(0.002 * std::cos(t), 0.001 * std::sin(t), 0.0005 * t); };
  path(0, 120, arc, fa, a);
  path(10, 130, [&](double t) { return Eigen::Vector3d(arc(t) + Eigen::Vector3d(0.0003, -0.0004, 0)); }, fb, b);
  EXPECT_NEAR(cor_path_rms(fa, a, fb, b, 5 * kDeg, 45 * kDeg, 15 * kDeg), 0.0005, 1e-9);  // |(0.3, -0.4)| mm
  EXPECT_NEAR(cor_path_rms(fa, a, fa, a, 5 * kDeg, 45 * kDeg, 15 * kDeg), 0.0, 1e-15);
}

TEST(CorPathRms, a_linearly_growing_offset_gives_the_rms_over_the_trimmed_shared_range) {
  std::vector<double> fa, fb;
  std::vector<Eigen::Vector3d> a, b;
  path(0, 120, [](double) { return Eigen::Vector3d::Zero(); }, fa, a);
  path(0, 100, [](double t) { return Eigen::Vector3d(0.001 * t, 0, 0); }, fb, b);
  // Shared 0..100 deg, trimmed 10 deg at each end: 10..90 every 5 deg.
  double sum = 0;
  int n = 0;
  for (double d = 10; d <= 90 + 1e-9; d += 5, ++n) sum += std::pow(0.001 * d * kDeg, 2);
  EXPECT_NEAR(cor_path_rms(fa, a, fb, b, 5 * kDeg, 45 * kDeg, 10 * kDeg), std::sqrt(sum / n), 1e-12);
}

TEST(CorPathRms, paths_sharing_too_little_flexion_are_a_process_error) {
  std::vector<double> fa, fb;
  std::vector<Eigen::Vector3d> a, b;
  path(0, 60, [](double) { return Eigen::Vector3d::Zero(); }, fa, a);
  path(40, 120, [](double) { return Eigen::Vector3d::Zero(); }, fb, b);
  EXPECT_THROW(cor_path_rms(fa, a, fb, b, 5 * kDeg, 45 * kDeg, 0.0), ProcessError);
}

// Tracks every degree over [lo, hi] deg of one bone flexing about A's z through the joint centre
// `c`, its pose then moved by `X_extra` (applied in the bone's own frame).
JointMeasure::Track flexing_track(const std::string& bone, double lo, double hi, const Eigen::Vector3d& c, const Eigen::Isometry3d& X_extra,
                                  std::vector<double>* flexion = nullptr) {
  JointMeasure::Track t{bone, {}};
  for (double d = lo; d <= hi + 1e-9; d += 1.0) {
    if (flexion) flexion->push_back(d * kDeg);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translate(c).rotate(Eigen::AngleAxisd(d * kDeg, Eigen::Vector3d::UnitZ())).translate(-c);
    t.X_AB.push_back(X * X_extra);
  }
  return t;
}

TEST(TrackingRms, a_shifted_bone_gives_its_shift_and_a_tilted_one_its_angle_about_the_joint_centre) {
  const Eigen::Vector3d c(0.002, -0.001, 0.0005);
  JointMeasure reference;
  reference.centre_A = c;
  reference.tracks.push_back(flexing_track("ulna", 0, 120, c, Eigen::Isometry3d::Identity(), &reference.track_flexion_rad));
  EXPECT_NEAR(tracking_rms(reference, reference, 5 * kDeg, 45 * kDeg).position_m, 0.0, 1e-15);

  JointMeasure shifted;
  Eigen::Isometry3d shift = Eigen::Isometry3d::Identity();
  shift.translation() = Eigen::Vector3d(0.0003, 0, -0.0004);  // in the bone's frame: 0.5 mm however it turns
  shifted.tracks.push_back(flexing_track("ulna", 10, 130, c, shift, &shifted.track_flexion_rad));
  const TrackingRms s = tracking_rms(reference, shifted, 5 * kDeg, 45 * kDeg);
  EXPECT_NEAR(s.position_m, 0.0005, 1e-12);
  EXPECT_NEAR(s.angle_rad, 0.0, 1e-12);

  // Tilted 2 deg about an axis through the joint centre: the centre stays, the angle is 2 deg.
  JointMeasure tilted;
  Eigen::Isometry3d tilt = Eigen::Isometry3d::Identity();
  tilt.translate(c).rotate(Eigen::AngleAxisd(2 * kDeg, Eigen::Vector3d::UnitX())).translate(-c);
  tilted.tracks.push_back(flexing_track("ulna", 0, 120, c, tilt, &tilted.track_flexion_rad));
  const TrackingRms t = tracking_rms(reference, tilted, 5 * kDeg, 45 * kDeg);
  EXPECT_NEAR(t.position_m, 0.0, 1e-12);
  EXPECT_NEAR(t.angle_rad, 2 * kDeg, 1e-12);

  JointMeasure other_bone = shifted;
  other_bone.tracks.front().bone = "radius";
  EXPECT_THROW(tracking_rms(reference, other_bone, 5 * kDeg, 45 * kDeg), ProcessError);
  JointMeasure short_sweep;
  short_sweep.tracks.push_back(flexing_track("ulna", 100, 130, c, Eigen::Isometry3d::Identity(), &short_sweep.track_flexion_rad));
  EXPECT_THROW(tracking_rms(reference, short_sweep, 5 * kDeg, 45 * kDeg), ProcessError);
}



// The terms of a measure against the native measure: no deficit for the native itself, the
// ROM deficit in degrees on either side, penetration beyond the allowance.
TEST(ImplantObjective, cost_terms_of_a_known_pair_of_measures) {
  test::TempDir dir;
  const sim::JointSpec spec = test::hinge_spec(dir);  // no simulation: only its tissues and bones
  JointMeasure native;
  path(0, 120, [](double) { return Eigen::Vector3d(0.001, 0, 0); }, native.cor_flexion_rad, native.cor_A);
  native.extension_rad = -5 * kDeg;
  native.flexion_rad = 130 * kDeg;
  native.slack_length_m.assign(spec.anatomy.tissues.size(), 0.05);
  ObjectiveSettings settings;
  const auto& family = mesh::implant::family(settings.family);
  const ImplantObjective objective(spec, mesh::implant::Placement{}, settings, Targets{native}, mesh::implant::default_values(family));
  const auto same = objective.terms(native);
  EXPECT_NEAR(same.at("cost"), 0.0, 1e-12);
  JointMeasure m = native;
  for (auto& p : m.cor_A) p.x() += 0.0002;           // 0.2 mm off
  m.flexion_rad = 120 * kDeg;                         // 10 deg short
  m.extension_rad = 0.0;                              // 5 deg short
  m.max_penetration_m = settings.penetration_allowance_m + 0.0005;
  const auto t = objective.terms(m);
  EXPECT_NEAR(t.at("cor_rms_mm"), 0.2, 1e-9);
  EXPECT_NEAR(t.at("rom_deficit_deg"), 15.0, 1e-9);
  EXPECT_NEAR(t.at("penetration_excess_mm"), 0.5, 1e-9);
  const CostWeights& w = settings.weights;
  EXPECT_NEAR(t.at("cost"), w.cor_rms_per_mm * 0.2 + w.rom_deficit_per_deg * 15.0 + w.penetration_per_mm * 0.5, 1e-9);
  EXPECT_EQ(t.count("tracking_rms_mm"), 0U);  // no tracks, no tracking terms

  // With tracks and tracking weights: a forearm 0.5 mm off at the joint adds its weighted distance.
  native.centre_A = Eigen::Vector3d(0.001, 0, 0);
  native.tracks.push_back(flexing_track("ulna", 0, 120, native.centre_A, Eigen::Isometry3d::Identity(), &native.track_flexion_rad));
  settings.weights.tracking_rms_per_mm = 2.0;
  settings.weights.orientation_rms_per_deg = 0.5;
  const ImplantObjective tracked(spec, mesh::implant::Placement{}, settings, Targets{native}, mesh::implant::default_values(family));
  JointMeasure off = native;
  Eigen::Isometry3d shift = Eigen::Isometry3d::Identity();
  shift.translation() = Eigen::Vector3d(0, 0.0005, 0);
  off.tracks = {flexing_track("ulna", 0, 120, native.centre_A, shift)};
  const auto u = tracked.terms(off);
  // The default step (0.0873 rad) falls between the tracks' whole degrees, where the poses'
  // translations are interpolated linearly along the arc: 1e-5 mm.
  EXPECT_NEAR(u.at("tracking_rms_mm"), 0.5, 1e-5);
  EXPECT_NEAR(u.at("orientation_rms_deg"), 0.0, 1e-9);
  EXPECT_NEAR(u.at("cost"), 2.0 * u.at("tracking_rms_mm"), 1e-12);
}

// The residual vector least squares works on: each block's squares sum to the square of its
// weighted cost term, its length does not depend on the implanted joint's range, and it is zero
// for the native itself.
TEST(ImplantObjective, residual_blocks_square_to_their_weighted_terms) {
  test::TempDir dir;
  const sim::JointSpec spec = test::hinge_spec(dir);
  JointMeasure native;
  path(0, 120, [](double) { return Eigen::Vector3d(0.001, 0, 0); }, native.cor_flexion_rad, native.cor_A);
  native.extension_rad = -5 * kDeg;
  native.flexion_rad = 130 * kDeg;
  native.slack_length_m.assign(spec.anatomy.tissues.size(), 0.05);
  native.centre_A = Eigen::Vector3d(0.001, 0, 0);
  native.tracks.push_back(flexing_track("ulna", 0, 120, native.centre_A, Eigen::Isometry3d::Identity(), &native.track_flexion_rad));
  ObjectiveSettings settings;
  settings.weights.cor_rms_per_mm = 2.0;
  settings.weights.tracking_rms_per_mm = 0.5;
  settings.weights.orientation_rms_per_deg = 0.25;
  const auto& family = mesh::implant::family(settings.family);
  const ImplantObjective objective(spec, mesh::implant::Placement{}, settings, Targets{native}, mesh::implant::default_values(family));
  const std::vector<double> zero = objective.residuals(native, objective.terms(native));
  for (double r : zero) EXPECT_NEAR(r, 0.0, 1e-9);

  JointMeasure m = native;
  for (auto& p : m.cor_A) p.y() += 0.0003;  // 0.3 mm off
  Eigen::Isometry3d tilt = Eigen::Isometry3d::Identity();
  tilt.translate(native.centre_A).rotate(Eigen::AngleAxisd(2 * kDeg, Eigen::Vector3d::UnitX())).translate(-native.centre_A);
  m.tracks = {flexing_track("ulna", 0, 120, native.centre_A, tilt)};
  m.flexion_rad = 126 * kDeg;  // 4 deg short
  const std::vector<double> r = objective.residuals(m, objective.terms(m));
  ASSERT_EQ(r.size(), zero.size());
  // Grid: every cor_step (0.0873 rad, a hair over 5 deg) from 15 deg to 105 deg of the native's
  // flexion: 18 points of 3 components.
  const std::size_t n = 18 * 3;
  ASSERT_EQ(r.size(), 3 * n + 2);  // COR, position, orientation, then ROM and penetration
  auto squares = [&](std::size_t from, std::size_t count) {
    double s = 0;
    for (std::size_t i = from; i < from + count; ++i) s += r[i] * r[i];
    return s;
  };
  const auto t = objective.terms(m);
  EXPECT_NEAR(squares(0, n), std::pow(2.0 * t.at("cor_rms_mm"), 2), 1e-9);
  EXPECT_NEAR(squares(n, n), std::pow(0.5 * t.at("tracking_rms_mm"), 2), 1e-9);
  EXPECT_NEAR(squares(2 * n, n), std::pow(0.25 * 2.0, 2), 1e-9);  // the 2 deg tilt as a rotation vector
  EXPECT_NEAR(r[3 * n], settings.weights.rom_deficit_per_deg * 4.0, 1e-9);
  EXPECT_NEAR(r[3 * n + 1], 0.0, 1e-12);

  // A shorter implanted sweep keeps the length: its curves are held at their ends.
  JointMeasure shorter = m;
  shorter.cor_flexion_rad.resize(41);  // to 80 deg
  shorter.cor_A.resize(41);
  EXPECT_EQ(objective.residuals(shorter, objective.terms(shorter)).size(), r.size());
}

}  // namespace
}  // namespace arthro::optimize
