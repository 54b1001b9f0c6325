// The implant objective's pieces that need no simulation: the COR path distance against paths
// whose distance is known, and the cost terms of a measure against the native one.
#include "optimize/implant_objective.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "mesh/implant/family.h"
#include "pipeline/internal/study.h"
#include "pipeline/joint_config.h"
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

// The terms of a measure against the native measure: no deficit for the native itself, the
// ROM deficit in degrees on either side, penetration beyond the allowance.
TEST(ImplantObjective, cost_terms_of_a_known_pair_of_measures) {
  const sim::JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  JointMeasure native;
  path(0, 120, [](double) { return Eigen::Vector3d(0.001, 0, 0); }, native.cor_flexion_rad, native.cor_A);
  native.extension_rad = -5 * kDeg;
  native.flexion_rad = 130 * kDeg;
  native.slack_length_m.assign(spec.tissues.size(), 0.05);
  ObjectiveSettings settings;
  const auto& family = mesh::implant::family(settings.family);
  const ImplantObjective objective(spec, pipeline::internal::placement_for(spec, family), settings, Targets{native}, mesh::implant::default_values(family));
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
}

TEST(ImplantObjective, the_equilibrium_model_starts_from_the_best_seat_where_the_clearance_cannot_be_reached) {
  // An implant at the corner of the axis box (found by SLSQP in the recovery): the ulna's notch
  // embraces it (most likely), and no push of the forearm reaches the 0.2 mm clearance. The dynamic model cannot
  // start there; the equilibrium model, whose cartilage may start compressed, starts from the best
  // seat, with the bone surfaces apart.
  sim::JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  ObjectiveSettings settings;
  settings.free = {"capitellum_sagittal_radius_mm", "trochlear_sulcus_radius_mm", "axis_offset_y_mm", "axis_offset_z_mm", "axis_varus_valgus_deg", "axis_internal_external_deg"};
  const std::vector<double> x = {11.249635144290394, 8.606224578500935, 2.0, -2.0, -1.0285712742152935, 0.4419789931464635};
  JointMeasure native;
  native.slack_length_m.assign(spec.tissues.size(), 0.05);
  const auto& family = mesh::implant::family(settings.family);
  for (const sim::JointModel model : {sim::JointModel::dynamic, sim::JointModel::equilibrium}) {
    spec.model = model;
    const ImplantObjective objective(spec, pipeline::internal::placement_for(spec, family), settings, Targets{native}, mesh::implant::default_values(family));
    if (model == sim::JointModel::dynamic) {
      EXPECT_THROW(objective.implanted_spec(objective.values(x)), ProcessError);
      continue;
    }
    double seat = 0;
    const sim::JointSpec seated = objective.implanted_spec(objective.values(x), nullptr, &seat);
    EXPECT_GT(seat, 0.0);
    EXPECT_LE(seat, settings.max_seat_m);
    Progress progress;
    EXPECT_NO_THROW(sim::build_joint(seated, progress));  // the bone surfaces do not cross
  }
}

}  // namespace
}  // namespace arthro::optimize
