// The sample elbow built from its spec (samples/elbow/joint.yaml): bones that start inside each
// other refused, every protocol run without a guard trip, the equilibrium model's pose parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "common/error.h"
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

}  // namespace
}  // namespace arthro::sim
