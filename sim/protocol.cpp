#include "sim/protocol.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "sim/equilibrium.h"
#include "sim/world.h"

namespace arthro::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Names {
  Protocol p;
  const char* name;
};
constexpr Names kNames[] = {{Protocol::settle, "settle"},
                            {Protocol::flexion_active, "flexion-active"},
                            {Protocol::flexion_passive, "flexion-passive"},
                            {Protocol::laxity, "laxity"}};

// Servo target over time after settling: from the settled angle up to max at the set speed,
// hold, down to min, hold.
struct SweepTarget {
  double start, max, min, speed, hold;
  double duration() const { return (max - start) / speed + hold + (max - min) / speed + hold; }
  double at(double t) const {
    const double up = (max - start) / speed;
    if (t < up) return start + speed * t;
    t -= up;
    if (t < hold) return max;
    t -= hold;
    const double down = (max - min) / speed;
    if (t < down) return max - speed * t;
    return min;
  }
};

class Runner {
 public:
  Runner(const Joint& joint, Run& run) : joint_(joint), run_(run), world_(model_for(joint, run.load_N)) {
    const double dt = joint.model.solver.time_step_s;
    record_every_ = std::max<long>(1, std::lround(1.0 / (joint.spec.output.rate_hz * dt)));
    run_.recording.time_step_s = dt;
    for (const auto& b : joint.model.bodies) run_.recording.body_names.push_back(b.name);
    for (const auto& t : joint.model.tissues) run_.recording.tissue_names.push_back(t.name);
    keep(0.0, kNaN);
  }

  // Steps for `seconds`; with a target function the servo acts about the proximal Z.
  template <class Target>
  void advance(double seconds, Target target, ScopedStep& step, double done, double share) {
    const double dt = joint_.model.solver.time_step_s;
    const long steps = std::lround(seconds / dt);
    const ServoSettings& servo = joint_.spec.passive.servo;
    for (long i = 1; i <= steps; ++i) {
      double torque = 0.0, goal = kNaN;
      if constexpr (!std::is_same_v<Target, std::nullptr_t>) {
        goal = target(static_cast<double>(i - 1) * dt);
        const FlexionReading f = flexion_of(joint_, world_.state().bodies);
        torque = std::clamp(servo.stiffness_Nm_per_rad * (goal - f.angle) - servo.damping_Nms_per_rad * f.rate, -servo.max_torque_Nm, servo.max_torque_Nm);
        world_.apply_wrench(joint_.distal, torque * flexion_axis(joint_, world_.state().bodies), Eigen::Vector3d::Zero());
        hold_pronation();
      }
      world_.step();
      check_reduced();
      if (++count_ % record_every_ == 0) keep(torque, goal);
      if (i % 500 == 0) step.update(done + share * static_cast<double>(i) / steps);
    }
  }

  double flexion() const { return flexion_of(joint_, world_.state().bodies).angle; }

  // The examiner's hand: holds pronation-supination at zero (the starting angle) between the
  // radius and the ulna, a spring and a damper on the radial styloid's turn about the forearm
  // axis (the analysis' pronation angle): a force at the styloid along the angle's gradient there
  // on the radius, and the opposite force on the ulna at the same point. The spring's are the
  // forces of the equilibrium model's 1/2 k pronation^2, which depends on the styloid's position
  // in the forearm frame only, so both models hold the forearm alike. The styloid is a long lever
  // on the forearm bones' tilt and on the ulna's turn about its own axis (the sample ulna's
  // smallest principal moment, from its mesh at 0.83 kg, is 3.8e-5 kg m^2), so an explicit
  // damper of the spec's coefficient can be unstable at the time step: it is capped at a quarter
  // of the explicit bound, 2 / (dt m^-1), with m^-1 the two bodies' inverse effective mass along
  // the styloid's turn (the damper is zero at rest, so the cap moves no equilibrium).
  void hold_pronation() {
    const PronationHold& h = joint_.spec.passive.pronation;
    if (joint_.radius < 0 || !(h.stiffness_Nm_per_rad > 0 || h.damping_Nms_per_rad > 0)) return;
    const auto& bodies = world_.state().bodies;
    const auto d = static_cast<std::size_t>(joint_.distal), r = static_cast<std::size_t>(joint_.radius);
    const PronationReading p = pronation_of(joint_, bodies);
    if (p.gradient_W.isZero()) return;  // the styloid on the forearm axis: no turn to hold
    // The inverse effective mass of the two bodies along the styloid's turn.
    double inverse_mass = 0.0;
    for (const std::size_t k : {r, d}) {
      const Body& body = joint_.model.bodies[k];
      const Eigen::Matrix3d R = bodies[k].X_WB.linear();
      const Eigen::Vector3d lever = (p.p_W - bodies[k].X_WB * body.p_B_com).cross(p.gradient_W);
      inverse_mass += p.gradient_W.squaredNorm() / body.mass_kg + lever.dot(R * body.I_com_B.inverse() * R.transpose() * lever);
    }
    const double damping = std::min(h.damping_Nms_per_rad, 0.5 / (joint_.model.solver.time_step_s * inverse_mass));
    const double moment = std::clamp(-h.stiffness_Nm_per_rad * p.angle - damping * p.rate, -h.max_torque_Nm, h.max_torque_Nm);
    const Eigen::Vector3d force_W = moment * p.gradient_W;
    for (const std::size_t k : {r, d}) {
      const double on = k == r ? 1.0 : -1.0;
      const Eigen::Vector3d com_W = bodies[k].X_WB * joint_.model.bodies[k].p_B_com;
      world_.apply_wrench(static_cast<int>(k), on * (p.p_W - com_W).cross(force_W), on * force_W);
    }
  }
  double time() const { return world_.state().time_s; }

 private:
  static Model model_for(const Joint& joint, double load_N) {
    Model m = joint.model;
    if (load_N != 0.0) {
      Load load = laxity_load(joint, load_N);
      const double t0 = joint.spec.settle.duration_s;
      load.profile.points = {{0.0, 0.0}, {t0, 0.0}, {t0 + std::max(1e-9, joint.spec.laxity.ramp_s), 1.0}};
      m.loads.push_back(load);
    }
    return m;
  }
  // A joint held only by contact and tissue can dislocate: stop instead of recording it.
  void check_reduced() const {
    const auto& bodies = world_.state().bodies;
    const double d = centre_displacement_m(joint_, bodies[static_cast<std::size_t>(joint_.proximal)].X_WB, bodies[static_cast<std::size_t>(joint_.distal)].X_WB);
    if (d > joint_.spec.anatomy.roles.max_displacement_m) {
      std::ostringstream msg;
      msg << "the joint dislocated at t = " << world_.state().time_s << " s (run '" << run_.name << "'): bone '" << joint_.spec.anatomy.roles.distal << "' moved "
          << d * 1e3 << " mm from '" << joint_.spec.anatomy.roles.proximal << "' (limit joint.max_displacement_mm = " << joint_.spec.anatomy.roles.max_displacement_m * 1e3
          << "); the tissues or the articular contact cannot hold it under this protocol";
      if (!joint_.model.force_fields.empty())
        msg << " (with solver.contact: elastic_foundation, a time_step_s too long for the cartilage layers' stiffness also does this: try half)";
      throw ProcessError(msg.str());
    }
  }
  void keep(double torque, double goal) {
    run_.recording.frames.push_back(world_.state());
    run_.servo_torque_Nm.push_back(torque);
    run_.servo_target_rad.push_back(goal);
  }

  const Joint& joint_;
  Run& run_;
  World world_;
  long record_every_ = 1;
  long count_ = 0;
};

void run_sweep(const Joint& joint, Run& run, ScopedStep& step, double done, double share) {
  Runner r(joint, run);
  // The servo holds the starting angle while the bones settle, so muscle tone cannot swing the
  // forearm before the sweep starts.
  const double settle = joint.spec.settle.duration_s;
  const double hold = r.flexion();
  r.advance(settle, [hold](double) { return hold; }, step, done, share * 0.1);
  run.settle_end_s = r.time();
  const PassiveSettings& p = joint.spec.passive;
  const SweepTarget target{r.flexion(), p.max_flexion_rad, p.min_flexion_rad, p.speed_rad_per_s, p.hold_s};
  r.advance(target.duration(), [&](double t) { return target.at(t); }, step, done + share * 0.1, share * 0.9);
}

}  // namespace

double muscle_activation(const JointSpec& spec, const std::string& muscle, double t_s) {
  double a = spec.muscle_tone;
  for (const auto& g : spec.active.groups)
    if (std::find(g.muscles.begin(), g.muscles.end(), muscle) != g.muscles.end()) a += g.activation.at(t_s, 0.0);
  return std::min(1.0, a);
}

std::vector<LaxityRun> laxity_runs(const JointSpec& spec) {
  std::vector<LaxityRun> runs{{"unloaded", 0.0}};
  for (const double f : spec.laxity.loads_N) {
    if (!(f > 0) || !std::isfinite(f)) throw InputError("protocols.laxity.loads_N: loads must be positive, got " + std::to_string(f));
    for (const double sign : {1.0, -1.0}) {
      std::ostringstream name;
      name << (sign > 0 ? "valgus_" : "varus_") << f << "N";
      runs.push_back({name.str(), sign * f});
    }
  }
  return runs;
}

Load laxity_load(const Joint& joint, double load_N) {
  // Perpendicular to the flexion plane: along the proximal frame's Z (to the right). A valgus
  // force moves the distal forearm laterally.
  const Eigen::Vector3d z_W = (joint.model.bodies[static_cast<std::size_t>(joint.proximal)].X_WB * joint.X_PA).linear().col(2);
  const double lateral = joint.spec.anatomy.roles.side == analysis::Side::right ? 1.0 : -1.0;
  const BoneSpec& distal = joint.spec.anatomy.bones[static_cast<std::size_t>(joint.distal)];
  const auto it = distal.landmarks_B.find(joint.spec.laxity.landmark);
  if (it == distal.landmarks_B.end())
    throw InputError("protocols.laxity.landmark: bone '" + distal.name + "' has no landmark '" + joint.spec.laxity.landmark + "'");
  Load load;
  load.body = joint.distal;
  load.p_B = it->second;
  load.force_N = load_N * lateral * z_W;
  return load;
}

Protocol parse_protocol(const std::string& name) {
  std::string list;
  for (const auto& n : kNames) {
    if (name == n.name) return n.p;
    list += (list.empty() ? "" : ", ") + std::string(n.name);
  }
  throw InputError("--protocol: unknown protocol '" + name + "' (expected one of " + list + ")");
}

std::string protocol_name(Protocol p) {
  for (const auto& n : kNames)
    if (n.p == p) return n.name;
  return "?";
}

std::vector<Run> run_protocol(const Joint& joint, Protocol protocol, Progress& progress) {
  if (joint.spec.model == JointModel::equilibrium) return run_protocol_equilibrium(joint, protocol, progress);
  const JointSpec& spec = joint.spec;
  if (!(spec.output.rate_hz > 0) || spec.output.rate_hz * spec.dynamic.solver.time_step_s > 1.0 + 1e-9)
    throw InputError("output.rate_hz: must be in (0, 1/time_step_s], got " + std::to_string(spec.output.rate_hz));
  if (!(spec.settle.duration_s >= 0)) throw InputError("protocols.settle.duration_s: must be >= 0");
  const PassiveSettings& p = spec.passive;
  if (protocol == Protocol::flexion_passive || protocol == Protocol::laxity) {
    if (!(p.speed_rad_per_s > 0)) throw InputError("protocols.flexion_passive.speed_deg_per_s: must be positive");
    if (!(p.max_flexion_rad > p.min_flexion_rad)) throw InputError("protocols.flexion_passive: max_flexion_deg must exceed min_flexion_deg");
  }
  std::vector<Run> runs;
  auto step = progress.step("simulate " + protocol_name(protocol));
  switch (protocol) {
    case Protocol::settle: {
      Run& run = runs.emplace_back();
      run.name = "settle";
      Runner r(joint, run);
      r.advance(spec.settle.duration_s, nullptr, step, 0.0, 1.0);
      run.settle_end_s = r.time();
      break;
    }
    case Protocol::flexion_passive: {
      Run& run = runs.emplace_back();
      run.name = "flexion";
      run_sweep(joint, run, step, 0.0, 1.0);
      break;
    }
    case Protocol::laxity: {
      const std::vector<LaxityRun> list = laxity_runs(spec);
      for (std::size_t i = 0; i < list.size(); ++i) {
        Run& run = runs.emplace_back();
        run.name = list[i].name;
        run.load_N = list[i].load_N;
        run_sweep(joint, run, step, static_cast<double>(i) / list.size(), 1.0 / list.size());
      }
      break;
    }
    case Protocol::flexion_active: {
      Run& run = runs.emplace_back();
      run.name = "active";
      Joint active = joint;
      const double t0 = spec.settle.duration_s;
      // Each muscle's activation: the tone plus the sum of its groups' schedules (clamped to 1),
      // sampled at every schedule's breakpoints after settling.
      for (Tissue& t : active.model.tissues) {
        if (t.kind != TissueKind::muscle) continue;
        std::vector<const TimeProfile*> mine;
        for (const auto& g : spec.active.groups)
          if (std::find(g.muscles.begin(), g.muscles.end(), t.name) != g.muscles.end()) mine.push_back(&g.activation);
        if (mine.empty()) continue;
        std::vector<double> times = {0.0, t0};
        for (const TimeProfile* p : mine)
          for (const auto& pt : p->points) times.push_back(t0 + std::max(0.0, pt.first));
        std::sort(times.begin(), times.end());
        times.erase(std::unique(times.begin(), times.end()), times.end());
        t.activation.points.clear();
        for (const double time : times) {
          t.activation.points.push_back({time, time >= t0 ? muscle_activation(spec, t.name, time - t0) : std::min(1.0, spec.muscle_tone)});
        }
      }
      check_model(active.model);
      Runner r(active, run);
      r.advance(t0, nullptr, step, 0.0, 0.1);
      run.settle_end_s = r.time();
      r.advance(spec.active.duration_s, nullptr, step, 0.1, 0.9);
      break;
    }
  }
  return runs;
}

}  // namespace arthro::sim
