#pragma once
// The protocols a joint is put through (settle, passive and active flexion, laxity under
// varus and valgus loads) and what each leaves: one or more recorded runs.
#include <string>
#include <vector>

#include "common/progress.h"
#include "sim/joint.h"
#include "sim/state.h"

namespace arthro::sim {

enum class Protocol { settle, flexion_active, flexion_passive, laxity };

/// "settle", "flexion-active", "flexion-passive", "laxity"; InputError naming the choices otherwise.
Protocol parse_protocol(const std::string& name);
std::string protocol_name(Protocol p);

/// How the equilibrium model found one recorded pose.
struct RunSolve {
  int iterations = 0;          ///< Newton iterations
  double residual_N = 0.0;     ///< largest residual force on a free bone
  double residual_Nm = 0.0;    ///< largest residual moment
  /// Smallest eigenvalue of the energy's Hessian in the free parameters (rotations in rad,
  /// translations in mm) [J]: near zero or negative where the equilibrium is not unique.
  double min_eigenvalue = 0.0;
};

/// One simulated run of a protocol.
struct Run {
  std::string name;             ///< "settle", "flexion", "unloaded", "valgus_7N", "varus_7N", ...
  double load_N = 0.0;          ///< laxity force at the distal forearm: > 0 valgus, < 0 varus
  double settle_end_s = 0.0;    ///< when the protocol's action started
  Recording recording;
  std::vector<double> servo_torque_Nm;   ///< per recorded frame (0 without servo)
  std::vector<double> servo_target_rad;  ///< per recorded frame (NaN without servo)
  std::vector<RunSolve> solves;          ///< equilibrium model: per recorded frame; dynamic: empty
};

/// The laxity protocol's runs: the unloaded sweep, then for each load its valgus and its varus
/// sweep. Names "unloaded", "valgus_7N", "varus_7N", ...; load_N > 0 valgus, < 0 varus.
/// InputError for a load that is not positive.
struct LaxityRun {
  std::string name;
  double load_N = 0.0;
};
std::vector<LaxityRun> laxity_runs(const JointSpec& spec);

/// The laxity force of `load_N` (constant; the caller ramps it): along the proximal frame's Z at
/// the initial pose (lateral for valgus), at the distal bone's laxity landmark. InputError when
/// the bone has no such landmark.
Load laxity_load(const Joint& joint, double load_N);

/// The active protocol's activation of `muscle` at `t_s` after settling: the muscle tone plus
/// the schedules of every group it belongs to, at most 1 (both models use it).
double muscle_activation(const JointSpec& spec, const std::string& muscle, double t_s);

/// Runs the protocol on the joint's model (joint.spec.model: the dynamic model here, the
/// equilibrium model in sim/equilibrium.h): every run starts from the spec's initial pose and
/// settles for spec.settle.duration_s first. Frames are recorded at spec.output.rate_hz.
/// ProcessError (from the engine's guard) names the body or tissue and the time.
std::vector<Run> run_protocol(const Joint& joint, Protocol protocol, Progress& progress);

}  // namespace arthro::sim
