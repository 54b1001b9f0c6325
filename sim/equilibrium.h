#pragma once
// The equilibrium joint model: each frame of a protocol is a pose of the free bones where the
// forces balance, found as a minimum of the potential energy by Newton's method, continued from
// the previous frame's pose. The energy: elastic-foundation contact of the cartilage layers on
// smooth signed-distance fields of the bones (sim/contact_law.h, sim/distance_field.h),
// ligaments and muscles along their paths with Blankevoort's curve (sim/ligament_law.h) and
// their activation, gravity, external loads, the examiner's pronation hold and the flexion
// servo (the dynamic model's servo at rest: a clamped torsion spring). The same joint spec and the same recording as the dynamic model (sim/protocol.h); the
// pose is a smooth function of the bones' geometry, which is what an optimiser needs.
//
// Pose parameters q (6 per free bone): the distal bone by its Grood-Suntay angles relative to
// the proximal frame (flexion, valgus, internal rotation [rad]) and the position of its joint
// centre in that frame [mm]; every other free bone by a rotation vector [rad] about its centre
// of mass and a translation of it [mm], relative to the distal bone.
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/progress.h"
#include "sim/joint.h"
#include "sim/protocol.h"

namespace arthro::sim {

/// What acts on the bones besides contact, tissue and gravity in one solve.
struct EnergyInputs {
  std::vector<double> activation;          ///< per tissue, replaces the spec's muscle tone when not empty
  std::vector<Load> loads;                 ///< constant forces (world frame) at points of bodies
  /// The flexion servo, as the dynamic model's at rest: a torsion spring on the flexion angle
  /// towards the target, its torque clamped at max (NaN target: no servo).
  double servo_target_rad = std::numeric_limits<double>::quiet_NaN();
  double servo_stiffness_Nm_per_rad = 0.0;
  double servo_max_torque_Nm = 0.0;
  double pronation_stiffness_Nm_per_rad = 0.0;  ///< the examiner's hold: 1/2 k (pronation)^2
  /// A spring on every parameter towards `anchor`, 1/2 sum_i k_i (q_i - anchor_i)^2 with k =
  /// anchor_stiffness (both of the energy's size; empty: none): the homotopy by which a run's
  /// first pose is reached from its start.
  Eigen::VectorXd anchor, anchor_stiffness;
};

/// The joint's potential energy as a function of the pose parameters, with its gradient and
/// Hessian. Built once per joint (it owns the distance fields, filled lazily as poses visit
/// them); not thread-safe.
class JointEnergy {
 public:
  /// InputError when the joint cannot be modelled this way (a fixed distal bone, a moving
  /// bone without a surface).
  explicit JointEnergy(const Joint& joint);
  ~JointEnergy();
  JointEnergy(const JointEnergy&) = delete;
  JointEnergy& operator=(const JointEnergy&) = delete;

  /// Number of parameters: the pose's (6 per free bone), then 3 per node of every wrapping
  /// chain (equilibrium.wrap: the node's world position [mm]).
  int size() const;
  int pose_size() const;                 ///< 6 per free bone: the first parameters
  /// Each wrapping chain's node parameters: (first index, count).
  std::vector<std::pair<int, int>> node_blocks() const;
  /// The spec's initial pose; the bones parameterised relative to the distal bone get their
  /// initial reference back (a run starts from the spec's pose, as in the dynamic model).
  Eigen::VectorXd initial();
  /// Every body's pose for parameters q.
  std::vector<Eigen::Isometry3d> poses(const Eigen::VectorXd& q) const;
  /// The parameters of given poses of every body (those of fixed bodies are ignored) and, with
  /// wrapping chains, the world positions of their nodes [m], chain after chain in tissue order
  /// (empty: where the spec's pose puts them): poses(parameters(X, nodes)) gives X back. How a
  /// solve starts from a pose found elsewhere (the dynamic model's).
  Eigen::VectorXd parameters(const std::vector<Eigen::Isometry3d>& X, const std::vector<Eigen::Vector3d>& nodes_W = {}) const;
  /// The nodes of this energy's wrapping chains in a state of the same joint (the dynamic
  /// model's), in the order parameters() takes them: a tissue's recorded path points count only
  /// when its chain is solved here (a band's via points are recorded too, and are not nodes).
  /// Empty when the state has no recorded nodes.
  std::vector<Eigen::Vector3d> wrapping_nodes(const State& s) const;
  /// Moves the reference of the bones parameterised relative to the distal bone to their pose
  /// at q and returns the same pose in the new parameters (their rotation vectors zero).
  Eigen::VectorXd recentre(const Eigen::VectorXd& q);

  struct Evaluation {
    double energy_J = 0.0;
    Eigen::VectorXd gradient;            ///< dE/dq (per rad, per mm)
    Eigen::MatrixXd hessian;
  };
  /// With `derivatives` false only energy_J is filled.
  Evaluation evaluate(const Eigen::VectorXd& q, const EnergyInputs& inputs, bool derivatives) const;

  /// The recorded state at q: poses (velocities zero), tissue lengths, tensions and forces,
  /// and one contact point per touching pair of bones (centre of pressure, resultant, deepest
  /// overlap).
  State state(const Eigen::VectorXd& q, const EnergyInputs& inputs, double time_s) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Newton's method with a line search from q on the free parameters (`free[i]` true); the
/// others stay where they are. Converged when every free bone's residual force and moment are
/// below the settings' tolerances; throws ProcessError naming `where` and the residual when it is
/// not within max_iterations.
/// With the flexion servo acting (and not at its torque limit), no wrapping chains and the
/// Hessian positive definite at the solution, `tangent` is the continuation's tangent there:
/// dq/d(servo target), H^-1 times the servo's stiffness on the flexion parameter (per rad of
/// target, zero for the parameters held); empty otherwise.
struct SolveResult {
  Eigen::VectorXd q;
  RunSolve report;
  Eigen::VectorXd tangent;
};
SolveResult solve_equilibrium(const JointEnergy& energy, const Eigen::VectorXd& q, const std::vector<bool>& free, const EnergyInputs& inputs,
                              const EquilibriumSettings& settings, const std::string& where);

/// run_protocol for joint.spec.model == equilibrium: the same runs, names and frames as the
/// dynamic model, each frame a solved pose; time is the protocol's time at its speeds (a sweep
/// reaches each flexion target when the dynamic model's servo would), velocities are finite
/// differences over it.
std::vector<Run> run_protocol_equilibrium(const Joint& joint, Protocol protocol, Progress& progress);

}  // namespace arthro::sim
