// The sample elbow built from its spec (samples/elbow/joint.yaml): bones that start inside each
// other refused, every protocol run without a guard trip, the equilibrium model's kinematics
// pinned, its pose parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <tuple>

#include "common/error.h"
#include "mesh/implant/family.h"
#include "optimize/implant_objective.h"
#include "pipeline/internal/study.h"
#include "pipeline/joint_config.h"
#include "sim/equilibrium.h"
#include "sim/joint.h"
#include "sim/joint_analysis.h"
#include "sim/protocol.h"
#include "support/temp_dir.h"

namespace arthro::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(ElbowSample, bones_that_start_inside_each_other_are_refused) {
  JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  spec.anatomy.bones[1].X_WB.translation() += Eigen::Vector3d(0, 0.006, 0);  // the ulna 6 mm up into the humerus
  Progress progress;
  EXPECT_THROW(build_joint(spec, progress), ProcessError);
}

// The sample elbow (samples/elbow/joint.yaml): starts without the bones crossing and stays
// reduced, with no guard trip, through every protocol.
TEST(ElbowSample, every_protocol_runs_without_a_guard_trip) {
  const JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  EXPECT_GT(joint.shell_spheres[1], 50);
  EXPECT_GT(joint.shell_fidelity[1].points, joint.shell_spheres[1]);  // the ulna's shell was measured
  EXPECT_EQ(joint.shell_fidelity[0].points, 0);                        // the fixed humerus has none
  EXPECT_GT(joint.initial_gap_m, -spec.anatomy.bones[0].cartilage_m - spec.anatomy.bones[1].cartilage_m);  // cartilage may start compressed, bone may not cross
  for (const Protocol p : {Protocol::settle, Protocol::flexion_passive, Protocol::flexion_active, Protocol::laxity}) {
    SCOPED_TRACE(protocol_name(p));
    std::vector<sim::Run> runs;
    ASSERT_NO_THROW(runs = run_protocol(joint, p, progress));
    const JointReport r = analyze_joint(joint_meta(joint, p), runs, AnalysisOptions{});
    EXPECT_LT(r.max_penetration_m, 0.002) << r.max_penetration_where;
    if (p == Protocol::flexion_passive) {
      EXPECT_GT(r.rom.flexion_rad, 100 * kDeg);
      EXPECT_LT(r.rom.extension_rad, 5 * kDeg);
    }
    if (p == Protocol::laxity) {
      EXPECT_EQ(r.laxity.size(), 2u);
    }
  }
}

// The sample's kinematics on the equilibrium model (its poses are exact and repeat), pinned to
// what was measured on 2026-12-25 with tolerances a regression would break: today's numbers,
// not the targets (docs/kinematics.md has both). Until the flexor bulk's flat end (as Bullet
// collides with it) replaced the capsule this model had taken it for, the forearm met the
// capsule's round end 20 mm lower: flexion ended at 113.4 deg, and the 15 N valgus run
// dislocated the ulna (24 mm at 2.36 s). The collateral ligaments' reference strains are the
// calibrated ones (bench/calibrate_ligaments.py; samples/elbow/README.md). Until the isometric
// bundles' origins moved onto the shaped cartilage's axis (2026-12-25) the flexion axis turned
// 16.05 deg, the forearm 14.3 deg about its own axis, and the COR path was 2.26 mm.
TEST(ElbowSample, equilibrium_kinematics_are_pinned) {
  JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  spec.model = JointModel::equilibrium;
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  AnalysisOptions options;
  options.smoothing_s = 0.0;
  const JointReport sweep = analyze_joint(joint_meta(joint, Protocol::flexion_passive), run_protocol(joint, Protocol::flexion_passive, progress), options);
  EXPECT_NEAR(sweep.rom.extension_rad / kDeg, -4.61, 1.0);
  EXPECT_NEAR(sweep.rom.flexion_rad / kDeg, 135.31, 2.0);
  EXPECT_EQ(sweep.rom.flexion.limited_by, "tissue");  // the posterior medial collateral most; the bulk not touched
  EXPECT_NEAR(sweep.valgus_range_rad / kDeg, 2.90, 0.5);
  EXPECT_LE(sweep.valgus_reversals, 1);  // turns back by more than 0.5 deg: 0 since 2026-12-25 (1 the day before, 3 before the bulk's end moved)
  EXPECT_NEAR(sweep.carrying_angle_rad / kDeg, 12.47, 0.5);
  // The ulna's turn about its own long axis as the posterior medial collateral tightens: what turns
  // the flexion axis (docs/kinematics.md, "What turns the flexion axis").
  EXPECT_NEAR(sweep.internal_range_rad / kDeg, 5.91, 2.0);
  std::size_t helical = 0;
  while (helical < sweep.cor.size() && sweep.cor[helical].method != "helical_axis") ++helical;
  ASSERT_LT(helical, sweep.cor.size());
  EXPECT_NEAR(sweep.cor_range[helical].range_sagittal_m * 1e3, 2.66, 0.7);
  EXPECT_NEAR(sweep.flexion_axis.translation_m * 1e3, 2.75, 1.0);
  EXPECT_NEAR(sweep.flexion_axis.rotation_rad / kDeg, 9.73, 3.0);
  std::map<std::string, analysis::Peak> peaks;
  for (const MomentArmCurve& c : sweep.moment_arms) peaks[c.muscle] = c.excursion_peak;
  for (const auto& [muscle, cm, deg] : std::vector<std::tuple<std::string, double, double>>{
           {"biceps", 4.80, 105},
           {"brachialis", 1.47, 52},
           {"brachioradialis", 7.34, 111},
           {"triceps", -2.31, 25},
           {"extensor_carpi_radialis_longus", 4.10, 111},
           {"pronator_teres", 1.75, 105}}) {
    SCOPED_TRACE(muscle);
    ASSERT_TRUE(peaks[muscle].found);
    EXPECT_NEAR(peaks[muscle].value * 100, cm, 0.1 * std::abs(cm));
    EXPECT_NEAR(peaks[muscle].at / kDeg, deg, 8.0);
  }
  // The perpendicular method takes the line of action where the path crosses the joint, so for
  // the muscles that insert far down the forearm it agrees with the excursion (at the insertion
  // it gave the wrong sign): within 20 % (on 2026-12-24 brachioradialis 11.6 %, ECRL 15.4 %).
  for (const MomentArmCurve& c : sweep.moment_arms)
    if (c.muscle == "brachioradialis" || c.muscle == "extensor_carpi_radialis_longus") {
      SCOPED_TRACE(c.muscle);
      ASSERT_TRUE(c.perpendicular_peak.found);
      EXPECT_GT(c.perpendicular_peak.value, 0.0);
      EXPECT_NEAR(c.perpendicular_peak.value, c.excursion_peak.value, 0.2 * c.excursion_peak.value);
    }
  const JointReport lax = analyze_joint(joint_meta(joint, Protocol::laxity), run_protocol(joint, Protocol::laxity, progress), options);
  ASSERT_EQ(lax.laxity.size(), 2u);
  ASSERT_EQ(lax.laxity[1].load_N, 15.0);
  std::map<int, double> at, at15;
  for (const LaxityCurve::At& a : lax.laxity[0].at_angles) at[static_cast<int>(std::lround(a.flexion_rad / kDeg))] = a.mean_rad / kDeg;
  for (const LaxityCurve::At& a : lax.laxity[1].at_angles) at15[static_cast<int>(std::lround(a.flexion_rad / kDeg))] = a.mean_rad / kDeg;
  ASSERT_TRUE(at.count(30) && at.count(90) && at15.count(90));
  EXPECT_NEAR(at[30], 5.12, 0.5);
  EXPECT_NEAR(at[90], 3.67, 0.5);
  EXPECT_GT(at[30], at[90]);  // wider below 40 deg, as Bottlang 2000 found
  EXPECT_NEAR(at15[90], 6.67, 0.8);
}

// The two models apply the same forces: the dynamic model held at a flexion comes to rest at an
// equilibrium of the equilibrium model (docs/simulation.md, "Agreement of the two models"). Both
// with the same contact (the elastic foundation, on the same samples) and the same wrapping
// chains (the whole-length law); the dynamic forearm is held at 100 deg of servo target for 3 s,
// and the equilibrium model solved from where it rests moves the ulna and the radius by less
// than 0.25 mm and 0.5 deg (issue 19's target: 0.5 mm and 1 deg; on 2026-12-24 0.03 mm and
// 0.08 deg, 0.12 mm and 0.13 deg; the radius, below, since its dish conforms). Before, the ulna moved 6.0 deg while the dynamic servo's
// torque twisted the forearm about its own axis and the pronation hold did not act at the
// styloid as the equilibrium model's does, and the radius 0.8 mm and 2 deg at 86 deg of flexion
// while the two models pressed differently decimated contact meshes.
TEST(ElbowSample, the_dynamic_model_at_rest_is_at_an_equilibrium_of_the_equilibrium_model) {
  JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  spec.dynamic.contact = DynamicContact::elastic_foundation;
  spec.dynamic.chains = DynamicChains::whole_length;
  spec.dynamic.solver.time_step_s = 0.0005;
  spec.equilibrium.wrap = true;
  spec.passive.max_flexion_rad = 100 * kDeg;
  spec.passive.min_flexion_rad = 95 * kDeg;
  spec.passive.speed_rad_per_s = 45 * kDeg;
  spec.passive.hold_s = 3.0;
  Progress progress;
  spec.model = JointModel::dynamic;
  const Joint dynamic = build_joint(spec, progress);
  const std::vector<sim::Run> runs = run_protocol(dynamic, Protocol::flexion_passive, progress);
  const sim::Run& run = runs.front();
  // The last frame of the hold at the top.
  std::size_t rest = 0;
  for (std::size_t i = 0; i < run.recording.frames.size(); ++i)
    if (run.servo_target_rad[i] == spec.passive.max_flexion_rad) rest = i;
  ASSERT_GT(run.recording.frames[rest].time_s, 3.0);
  const State& s = run.recording.frames[rest];

  spec.model = JointModel::equilibrium;
  const Joint joint = build_joint(spec, progress);
  JointEnergy energy(joint);
  energy.initial();
  std::vector<Eigen::Isometry3d> X;
  for (const BodyState& b : s.bodies) X.push_back(b.X_WB);
  Eigen::VectorXd q = energy.parameters(X, energy.wrapping_nodes(s));
  EnergyInputs in;
  in.servo_target_rad = spec.passive.max_flexion_rad;
  in.servo_stiffness_Nm_per_rad = spec.passive.servo.stiffness_Nm_per_rad;
  in.servo_max_torque_Nm = spec.passive.servo.max_torque_Nm;
  in.pronation_stiffness_Nm_per_rad = spec.passive.pronation.stiffness_Nm_per_rad;
  // The chains settle on the bones first (their nodes buzz in the dynamic model), then all.
  std::vector<bool> chains(static_cast<std::size_t>(energy.size()), false), all(static_cast<std::size_t>(energy.size()), true);
  for (const auto& [first, count] : energy.node_blocks())
    for (int k = 0; k < count; ++k) chains[static_cast<std::size_t>(first + k)] = true;
  EquilibriumSettings settings = spec.equilibrium;
  settings.max_iterations = 400;
  q = solve_equilibrium(energy, q, chains, EnergyInputs{}, settings, "chains").q;
  q = solve_equilibrium(energy, q, all, in, settings, "from the dynamic rest").q;
  // The ulna within 0.25 mm and 0.5 deg; the radius, whose dish conforms to the capitellum since
  // 2026-12-25 (0.28 mm and 0.53 deg that day; 0.26 mm and 0.63 deg after a 5 s hold, so it is no
  // slower settling), within issue 19's 0.5 mm and 1 deg.
  for (const auto& [bone, mm, deg] : {std::tuple<int, double, double>{joint.distal, 0.25, 0.5}, {joint.radius, 0.5, 1.0}}) {
    SCOPED_TRACE(spec.anatomy.bones[static_cast<std::size_t>(bone)].name);
    const Eigen::Isometry3d X_rest = energy.poses(q)[static_cast<std::size_t>(bone)];
    const Eigen::Isometry3d& X_dyn = s.bodies[static_cast<std::size_t>(bone)].X_WB;
    EXPECT_LT((X_rest * joint.p_D_centre - X_dyn * joint.p_D_centre).norm(), mm * 1e-3);
    EXPECT_LT(Eigen::AngleAxisd(X_dyn.linear().transpose() * X_rest.linear()).angle(), deg * kDeg);
  }
}

// The dynamic model on the elastic foundation reads the bones as the equilibrium model does
// (canonical order, fixed bones whole), so both press the same samples on the same fields; on its
// shells it keeps the file's order, and its own decimation.
TEST(ElbowSample, the_dynamic_model_on_the_elastic_foundation_has_the_equilibrium_models_contact_meshes) {
  JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  Progress progress;
  spec.model = JointModel::equilibrium;
  const Joint eq = build_joint(spec, progress);
  spec.model = JointModel::dynamic;
  const Joint shells = build_joint(spec, progress);
  spec.dynamic.contact = DynamicContact::elastic_foundation;
  const Joint ef = build_joint(spec, progress);
  for (std::size_t b = 0; b < spec.anatomy.bones.size(); ++b) {
    SCOPED_TRACE(spec.anatomy.bones[b].name);
    ASSERT_TRUE(eq.contact_B[b] && ef.contact_B[b] && shells.contact_B[b]);
    EXPECT_EQ(ef.contact_B[b]->V, eq.contact_B[b]->V);
    EXPECT_EQ(ef.contact_B[b]->F, eq.contact_B[b]->F);
    EXPECT_FALSE(shells.contact_B[b]->V.rows() == eq.contact_B[b]->V.rows() && shells.contact_B[b]->V == eq.contact_B[b]->V);
  }
}

TEST(JointEnergy, parameters_of_poses_give_the_poses_back) {
  const std::filesystem::path file = test::source_path("samples/elbow/joint.yaml");
  JointSpec spec = pipeline::load_joint_spec(file);
  spec.model = JointModel::equilibrium;
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  JointEnergy energy(joint);
  Eigen::VectorXd q = energy.initial();
  ASSERT_EQ(q.size(), 12);  // ulna and radius
  const double turn[12] = {0.9, 0.05, -0.1, 1.5, -2.0, 0.7, 0.2, -0.15, 0.1, 0.8, 0.3, -0.6};
  for (int i = 0; i < 12; ++i) q[i] += turn[i];
  const Eigen::VectorXd back = energy.parameters(energy.poses(q));
  EXPECT_LT((back - q).cwiseAbs().maxCoeff(), 1e-12) << (back - q).transpose();
  EXPECT_THROW(energy.parameters({}), InputError);
}

// The examiner's hold on pronation, E = k phi^2 / 2: its gradient and Hessian against central
// differences of the energy with and without it, at a pronated pose. It turns the radius only:
// the ulna's parameters get none of it.
TEST(JointEnergy, the_pronation_hold_has_the_derivatives_of_its_energy) {
  JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  spec.model = JointModel::equilibrium;
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  JointEnergy energy(joint);
  Eigen::VectorXd q = energy.initial();
  q.segment<3>(6) += Eigen::Vector3d(0.05, 0.2, -0.03);  // the radius turned (pronated) about the forearm
  EnergyInputs free, held;
  held.pronation_stiffness_Nm_per_rad = 2.0;
  auto hold = [&](const Eigen::VectorXd& x) { return energy.evaluate(x, held, false).energy_J - energy.evaluate(x, free, false).energy_J; };
  const JointEnergy::Evaluation a = energy.evaluate(q, held, true), b = energy.evaluate(q, free, true);
  const Eigen::VectorXd g = a.gradient - b.gradient;
  const Eigen::MatrixXd H = a.hessian - b.hessian;
  EXPECT_GT(hold(q), 1e-4);  // pronated: the hold pulls back
  for (int i = 0; i < 12; ++i) {
    SCOPED_TRACE(i);
    const double e = 1e-5;
    Eigen::VectorXd up = q, down = q;
    up[i] += e;
    down[i] -= e;
    EXPECT_NEAR(g[i], (hold(up) - hold(down)) / (2 * e), 1e-6);
    for (int j = 0; j < 12; ++j) {
      Eigen::VectorXd uu = up, ud = up, du = down, dd = down;
      uu[j] += e, ud[j] -= e, du[j] += e, dd[j] -= e;
      EXPECT_NEAR(H(i, j), (hold(uu) - hold(ud) - hold(du) + hold(dd)) / (4 * e * e), 1e-3) << "j " << j;
    }
    if (i < 6) {
      EXPECT_EQ(g[i], 0.0);  // the ulna's parameters
    }
  }
}

// The implanted joint's COR path is a smooth function of the implant: at the two-parameter
// recovery test's truth (the axis moved by y 0.8, z -0.6 mm), moving the axis by 2 um moves the
// COR path, as the objective measures it, by about 2 um. Before the first pose was reached by
// continuation from the start (2026-12-24), the damped Newton solve from a start 1.35 um away
// landed in the other of two equilibria about 1 deg apart in the ulna's axial rotation near
// extension, and the COR RMS was 0.136 mm (docs/optimize.md, "Two equilibria near extension").
TEST(ElbowSample, an_implant_moved_by_micrometres_moves_the_cor_path_in_proportion) {
  JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  spec.model = JointModel::equilibrium;
  const auto& family = mesh::implant::family("distal_humerus");
  std::vector<double> truth = mesh::implant::default_values(family);
  truth[static_cast<std::size_t>(mesh::implant::parameter_index(family, "axis_offset_y_mm"))] = 0.8;
  truth[static_cast<std::size_t>(mesh::implant::parameter_index(family, "axis_offset_z_mm"))] = -0.6;
  Progress quiet;
  optimize::ObjectiveSettings settings;
  settings.family = family.name();
  const optimize::JointMeasure native = optimize::measure_joint(spec, 0.0, quiet, settings.cor_window_rad);
  const optimize::ImplantObjective objective(spec, pipeline::internal::placement_for(spec, family), settings, optimize::Targets{native}, truth);
  std::vector<double> moved = truth;
  moved[static_cast<std::size_t>(mesh::implant::parameter_index(family, "axis_offset_y_mm"))] -= 0.002;
  std::vector<optimize::JointMeasure> m;
  for (const std::vector<double>* x : {&truth, &moved}) {
    const Joint joint = build_joint(objective.implanted_spec(*x), quiet);
    m.push_back(optimize::measure_runs(joint, Protocol::flexion_passive, run_protocol(joint, Protocol::flexion_passive, quiet), settings.cor_window_rad));
  }
  const double rms = optimize::cor_path_rms(m[0].cor_flexion_rad, m[0].cor_A, m[1].cor_flexion_rad, m[1].cor_A, settings.cor_step_rad, settings.min_overlap_rad,
                                            settings.cor_trim_rad);
  EXPECT_LT(rms * 1e3, 0.006);  // 0.0023 mm on 2026-12-24
  EXPECT_GT(rms * 1e3, 0.0005);  // it does move
}

}  // namespace
}  // namespace arthro::sim
