#include "sim/equilibrium_scenes.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include "common/error.h"
#include "common/units.h"
#include "mesh/shapes.h"
#include "sim/contact_law.h"
#include "sim/equilibrium.h"
#include "sim/joint.h"
#include "sim/joint_analysis.h"
#include "sim/ligament_law.h"
#include "sim/protocol.h"
#include "sim/wrap_geometry.h"

namespace arthro::sim {

namespace {

using Params = std::map<std::string, std::vector<double>>;

constexpr double kMm = 1e-3;
constexpr double kGravity = 9.81;

double one(const Params& p, const std::string& key) { return p.at(key).front(); }

std::string case_of(const std::string& key, double v) {
  std::ostringstream s;
  s << key << "=" << v;
  return s.str();
}

std::vector<SceneParameter> solver_keys(double spacing_mm) {
  return {{"field_spacing_mm", {spacing_mm}, "grid of the bones' signed-distance fields", 0.05, 5},
          {"force_tolerance_N", {1e-6}, "a pose is converged when the residual force is below this", 1e-12, 1},
          {"moment_tolerance_Nm", {1e-7}, "... and the residual moment below this", 1e-12, 1},
          {"max_iterations", {80}, "Newton iterations per pose", 1, 10000}};
}

EquilibriumSettings settings_from(const Params& p) {
  EquilibriumSettings s;
  s.field_spacing_m = one(p, "field_spacing_mm") * kMm;
  s.force_tolerance_N = one(p, "force_tolerance_N");
  s.moment_tolerance_Nm = one(p, "moment_tolerance_Nm");
  s.max_iterations = static_cast<int>(std::lround(one(p, "max_iterations")));
  return s;
}

std::shared_ptr<const TriMesh> shared(TriMesh m) { return std::make_shared<const TriMesh>(std::move(m)); }

// A fixed proximal bone whose anatomical frame is the world's (origin at `centre`, Y up, Z to
// the right) and a moving distal bone whose forearm frame starts aligned with it: the flexion
// angle is the distal bone's turn about world Z through `centre`.
JointSpec two_bodies(const std::string& name, std::shared_ptr<const TriMesh> fixed_mesh, std::shared_ptr<const TriMesh> moving_mesh,
                     const Eigen::Vector3d& centre, const Eigen::Vector3d& moving_at, const Params& p) {
  JointSpec spec;
  spec.name = name;
  spec.model = JointModel::equilibrium;
  spec.equilibrium = settings_from(p);
  spec.gravity_W = Eigen::Vector3d::Zero();
  BoneSpec a;
  a.name = "fixed";
  a.mesh = std::move(fixed_mesh);
  a.fixed = true;
  a.contact_faces = 0;
  a.landmarks_B = {{"medial_epicondyle", centre - Eigen::Vector3d(0, 0, 0.02)},
                   {"lateral_epicondyle", centre + Eigen::Vector3d(0, 0, 0.02)},
                   {"head_centre", centre + Eigen::Vector3d(0, 0.3, 0)}};
  BoneSpec b;
  b.name = "moving";
  b.mesh = std::move(moving_mesh);
  b.contact_faces = 0;
  b.mass_kg = 1.0;
  b.X_WB.translation() = moving_at;
  const Eigen::Vector3d c_B = centre - moving_at;
  b.landmarks_B = {{"ulnar_styloid", c_B - Eigen::Vector3d(0, 0.25, 0)}, {"radial_styloid", c_B + Eigen::Vector3d(0, -0.25, 0.02)}};
  spec.anatomy.bones = {a, b};
  spec.anatomy.roles.proximal = "fixed";
  spec.anatomy.roles.distal = "moving";
  spec.anatomy.roles.centre_P = centre;
  return spec;
}

// Solves for the free pose parameters (indices into q: 0-2 flexion, valgus, internal rotation
// [rad]; 3-5 the joint centre's position [mm] in the fixed frame) with everything else held.
Eigen::VectorXd solve(const JointEnergy& energy, const std::vector<int>& free_params, const EnergyInputs& in, const EquilibriumSettings& s,
                      const std::string& where, SceneResult& r, Eigen::VectorXd q) {
  std::vector<bool> free(static_cast<std::size_t>(energy.size()), false);
  for (int i : free_params) free[static_cast<std::size_t>(i)] = true;
  const SolveResult out = solve_equilibrium(energy, q, free, in, s, where);
  r.steps += out.report.iterations;
  return out.q;
}

// --- sphere-layer ---------------------------------------------------------------------------

// Force of a rigid sphere of radius R pushed a depth d into a pair of layers of summed
// thickness h and modulus K (p = K d/h, or -K ln(1 - d/h)), integrated over the sphere's cap:
// on a sphere the area between two heights is 2 pi R dz, and the overlap is linear in the height.
double sphere_force(double R, double K, double h, double d, bool nonlinear) {
  if (!nonlinear) return kPi * R * K * d * d / h;
  const double t = d / h;
  return 2.0 * kPi * R * K * h * ((1.0 - t) * std::log1p(-t) + t);
}

SceneResult sphere_layer(const Params& p, Progress& progress) {
  SceneResult r;
  const double R = one(p, "radius_mm") * kMm, t = one(p, "layer_mm") * kMm;
  const double E = one(p, "modulus_MPa") * 1e6, nu = one(p, "poisson_ratio");
  const double K = aggregate_modulus(E, nu), h = 2.0 * t;
  const int levels = static_cast<int>(std::lround(one(p, "sphere_levels")));
  const double half = 1.5 * R;
  auto block = shared(mesh::box({-half, -R, -half}, {half, 0.0, half}));
  auto ball = shared(mesh::sphere(R, levels));
  Plot plot{"force_indentation", "force against indentation", "indentation [mm]", "force [N]", false, false, {}};
  for (double law : p.at("law")) {
    const bool nonlinear = law >= 0.5;
    // The formula holds while the bone surfaces stay apart (d < h) and, for the nonlinear law,
    // short of where the model continues it along its tangent (ContactLaw::kNonlinearCap).
    const double deepest = nonlinear ? ContactLaw::kNonlinearCap * h : h;
    for (double F : p.at("loads_N"))
      if (F > sphere_force(R, K, h, deepest, nonlinear))
        throw InputError("--set loads_N=" + std::to_string(F) + ": presses the " + std::string(nonlinear ? "nonlinear" : "linear") + " layers deeper than " +
                         std::to_string(deepest / kMm) + " mm, where the formula no longer describes the model (at most " +
                         std::to_string(sphere_force(R, K, h, deepest, nonlinear)) + " N for these layers)");
    Series measured{nonlinear ? "nonlinear: model" : "linear: model", {}, {}, false, nonlinear ? 2 : 0};
    Series exact{nonlinear ? "nonlinear: formula" : "linear: formula", {}, {}, true, nonlinear ? 3 : 1};
    for (double F : p.at("loads_N")) {
      const std::string label = std::string(nonlinear ? "nonlinear" : "linear") + " " + case_of("load_N", F);
      auto step = progress.step("sphere-layer " + label);
      // Start half-way to the linear law's indentation: the solver has to find the rest.
      const double d0 = 0.5 * std::min(std::sqrt(F * h / (kPi * R * K)), 0.5 * h);
      const Eigen::Vector3d centre(0, R + h - d0, 0);
      JointSpec spec = two_bodies("sphere-layer", block, ball, centre, centre, p);
      spec.equilibrium.contact_law = nonlinear ? ContactLawKind::nonlinear : ContactLawKind::linear;
      for (BoneSpec& b : spec.anatomy.bones) b.cartilage_m = t, b.cartilage_modulus_Pa = E, b.cartilage_poisson_ratio = nu;
      // Contact samples only where the sphere can touch: a cap 3 contact radii wide.
      spec.anatomy.bones[1].articular.spheres = {{Eigen::Vector3d(0, -R, 0), std::max(3.0 * std::sqrt(2.0 * R * 0.5 * h), 4 * kMm)}};
      const Joint joint = build_joint(spec, progress);
      JointEnergy energy(joint);
      EnergyInputs in;
      in.loads = {Load{1, {0, -F, 0}, {0, 0, 0}, {0, 0, 0}, LoadFrame::world, {}}};
      const Eigen::VectorXd q = solve(energy, {4}, in, spec.equilibrium, "sphere-layer " + label, r, energy.initial());
      const double d = h - (centre.y() + q[4] * kMm - R);  // q[4]: the centre's rise from where it started
      const double expected = sphere_force(R, K, h, d, nonlinear);
      r.metrics.push_back(compare_metric("force_at_indentation_N", label, F, expected, one(p, "tolerance_rel"), 0.0,
                                         "the load against the elastic-foundation force at the solved indentation " + std::to_string(d / kMm) + " mm"));
      // The indentation the formula gives for the load (its inverse, by bisection: F grows with d).
      double lo = 0.0, hi = nonlinear ? h : 2.0 * h;
      for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) (sphere_force(R, K, h, 0.5 * (lo + hi), nonlinear) < F ? lo : hi) = 0.5 * (lo + hi);
      r.metrics.push_back(compare_metric("indentation_mm", label, d / kMm, 0.5 * (lo + hi) / kMm, one(p, "tolerance_rel"), 0.0, "solved indentation against the formula's for the load"));
      measured.x.push_back(d / kMm), measured.y.push_back(F);
    }
    // The formula as a curve over the measured range.
    const double top = measured.x.empty() ? 0.0 : *std::max_element(measured.x.begin(), measured.x.end());
    for (int i = 0; i <= 40; ++i) {
      const double d = top * kMm * i / 40.0;
      exact.x.push_back(d / kMm), exact.y.push_back(sphere_force(R, K, h, d, nonlinear));
    }
    plot.series.push_back(std::move(exact));
    plot.series.push_back(std::move(measured));
  }
  r.plots.push_back(std::move(plot));
  return r;
}

// --- ligament-curve -------------------------------------------------------------------------

// The strain at which Blankevoort's curve carries `F`: the inverse of blankevoort_tension.
double blankevoort_strain(double F, double k, double toe) {
  if (toe > 0 && F < 0.5 * k * toe) return std::sqrt(2.0 * toe * F / k);
  return F / k + 0.5 * toe;
}

SceneResult ligament_curve(const Params& p, Progress& progress) {
  SceneResult r;
  const double L0 = one(p, "slack_length_mm") * kMm, k = one(p, "stiffness_N_per_strain"), toe = one(p, "toe_strain");
  const double s = 10 * kMm;  // half-size of the anchor and of the block
  auto anchor = shared(mesh::box({-s, L0, -s}, {s, L0 + 2 * s, s}));
  auto cube = shared(mesh::box({-s, -2 * s, -s}, {s, 0.0, s}));
  Plot plot{"force_strain", "Blankevoort force-strain", "strain", "force [N]", false, false, {}};
  Series measured{"model", {}, {}, false, 0}, exact{"Blankevoort 1991", {}, {}, true, 1};
  for (double F : p.at("loads_N")) {
    const std::string label = case_of("load_N", F);
    auto step = progress.step("ligament-curve " + label);
    // The block's top starts at the slack length below the anchor, centre of the joint there.
    JointSpec spec = two_bodies("ligament-curve", anchor, cube, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), p);
    TissueSpec lig;
    lig.name = "ligament";
    lig.origin = {"fixed", {0, L0, 0}};
    lig.insertion = {"moving", {0, 0, 0}};
    lig.stiffness_N_per_m = k / L0;
    lig.slack_length_m = L0;
    lig.toe_strain = toe;
    spec.anatomy.tissues = {lig};
    const Joint joint = build_joint(spec, progress);
    JointEnergy energy(joint);
    EnergyInputs in;
    in.loads = {Load{1, {0, -F, 0}, {0, 0, 0}, {0, -s, 0}, LoadFrame::world, {}}};
    const double expected = blankevoort_strain(F, k, toe);
    // Start half-way to the answer (at the slack length the toe region has no stiffness).
    Eigen::VectorXd q = energy.initial();
    q[4] -= 0.5 * expected * L0 / kMm;
    q = solve(energy, {4}, in, spec.equilibrium, "ligament-curve " + label, r, q);
    const double strain = (L0 - q[4] * kMm) / L0 - 1.0;
    // The solver stops within force_tolerance_N: that much load is a strain of about tol / slope.
    const double slope = blankevoort_stiffness(L0 * (1 + expected), L0, k, toe) * L0;
    const double tol = std::max(1e-9, 10.0 * one(p, "force_tolerance_N") / slope / expected);
    r.metrics.push_back(compare_metric("strain", label, strain, expected, tol, 0.0, "strain under the load against the inverse of Blankevoort's curve; tolerance: ten times the solver's force tolerance"));
    measured.x.push_back(strain), measured.y.push_back(F);
  }
  const double top = measured.x.empty() ? 0.0 : *std::max_element(measured.x.begin(), measured.x.end());
  for (int i = 0; i <= 60; ++i) {
    const double e = top * i / 60.0;
    exact.x.push_back(e), exact.y.push_back(blankevoort_tension(L0 * (1 + e), L0, k, toe));
  }
  plot.series = {std::move(exact), std::move(measured)};
  r.plots.push_back(std::move(plot));
  return r;
}

// --- torsion-pendulum -----------------------------------------------------------------------

SceneResult torsion_pendulum(const Params& p, Progress& progress) {
  SceneResult r;
  const double L = one(p, "length_mm") * kMm, m = one(p, "mass_kg"), k = one(p, "stiffness_Nm_per_rad");
  const double s = 5 * kMm;
  auto pivot = shared(mesh::box({-2 * s, 4 * s, -2 * s}, {2 * s, 8 * s, 2 * s}));
  auto bob = shared(mesh::box({-s, -s, -s}, {s, s, s}));
  Plot plot{"balance", "spring against gravity", "servo target [deg]", "angle [deg]", false, false, {}};
  if (!(k > m * kGravity * L))
    throw InputError("--set stiffness_Nm_per_rad=" + std::to_string(k) + ": must exceed m g L = " + std::to_string(m * kGravity * L) +
                     " N m, or the pendulum has more than one balance");
  Series measured{"model", {}, {}, false, 0}, exact{"k (theta - target) + m g L sin theta = 0", {}, {}, true, 1};
  for (double target_deg : p.at("target_deg")) {
    const std::string label = case_of("target_deg", target_deg);
    auto step = progress.step("torsion-pendulum " + label);
    // The bob hangs L below the pivot; flexion turns it about world Z through the pivot.
    JointSpec spec = two_bodies("torsion-pendulum", pivot, bob, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, -L, 0), p);
    spec.anatomy.bones[1].mass_kg = m;
    spec.gravity_W = {0, -kGravity, 0};
    const Joint joint = build_joint(spec, progress);
    JointEnergy energy(joint);
    EnergyInputs in;
    in.servo_target_rad = target_deg * kDegToRad;
    in.servo_stiffness_Nm_per_rad = k;
    in.servo_max_torque_Nm = 1e6;
    const Eigen::VectorXd q = solve(energy, {0}, in, spec.equilibrium, "torsion-pendulum " + label, r, energy.initial());
    // The balance by Newton on the scalar equation (convex when k > m g L).
    const double target = target_deg * kDegToRad, mgL = m * kGravity * L;
    double theta = target;
    for (int i = 0; i < 100; ++i) {
      const double f = k * (theta - target) + mgL * std::sin(theta), df = k + mgL * std::cos(theta);
      const double step_rad = f / df;
      theta -= step_rad;
      if (std::abs(step_rad) < 1e-15) break;
    }
    r.metrics.push_back(compare_metric("angle_rad", label, q[0], theta, one(p, "tolerance_rad"), 1.0, "balance angle, absolute error [rad]"));
    measured.x.push_back(target_deg), measured.y.push_back(q[0] / kDegToRad);
    exact.x.push_back(target_deg), exact.y.push_back(theta / kDegToRad);
  }
  plot.series = {std::move(exact), std::move(measured)};
  r.plots.push_back(std::move(plot));
  return r;
}

// The finite helical axes of a turn about world Z through the fixed frame's origin: how far
// they pass from it (a metric) and where (a plot).
void report_axes(const analysis::CorPath& helical, const std::string& label, double tolerance_mm, const std::string& centre, SceneResult& r) {
  double off = 0.0;
  for (const auto& pt : helical.points) off = std::max(off, pt.p_A.head<2>().norm());
  r.metrics.push_back(compare_metric("axis_off_centre_mm", label, off / kMm, 0.0, tolerance_mm, 1.0,
                                     "largest distance of the finite helical axes from the " + centre + " [mm], over " + std::to_string(helical.points.size()) + " axes"));
  Plot plot{"helical_axis", "finite helical axes in the sagittal plane", "x [mm]", "y [mm]", false, false, {}};
  Series axes{"axes", {}, {}, false, 0};
  for (const auto& pt : helical.points) axes.x.push_back(pt.p_A.x() / kMm), axes.y.push_back(pt.p_A.y() / kMm);
  plot.series.push_back(std::move(axes));
  r.plots.push_back(std::move(plot));
}

// --- cylinder-groove ------------------------------------------------------------------------

// A cylinder of radius_mm (segments facets) in a groove clearance_mm larger, pressed in by its
// weight (mass_kg), swept by the servo from 0 to max_flexion_deg and back.
JointSpec groove_spec(const std::string& name, const Params& p) {
  const double R = one(p, "radius_mm") * kMm, c = one(p, "clearance_mm") * kMm;
  const int segments = static_cast<int>(std::lround(one(p, "segments")));
  auto groove = shared(mesh::trough(R + c, 2.5 * R, segments, 11));
  auto spool = shared(mesh::cylinder(R, 2.0 * R, segments, 9));
  JointSpec spec = two_bodies(name, groove, spool, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), p);
  for (BoneSpec& b : spec.anatomy.bones) b.cartilage_m = 0.5 * c;
  spec.anatomy.bones[1].mass_kg = one(p, "mass_kg");
  spec.gravity_W = {0, -kGravity, 0};
  spec.settle.duration_s = 0.2;
  spec.passive.min_flexion_rad = 0.0;
  spec.passive.max_flexion_rad = one(p, "max_flexion_deg") * kDegToRad;
  spec.passive.hold_s = 0.1;
  spec.equilibrium.flexion_step_rad = one(p, "flexion_step_deg") * kDegToRad;
  return spec;
}

SceneResult cylinder_groove(const Params& p, Progress& progress) {
  SceneResult r;
  const int segments = static_cast<int>(std::lround(one(p, "segments")));
  const JointSpec spec = groove_spec("cylinder-groove", p);
  const Joint joint = build_joint(spec, progress);
  const std::vector<Run> runs = run_protocol(joint, Protocol::flexion_passive, progress);
  for (const Run& run : runs)
    for (const RunSolve& solve : run.solves) r.steps += solve.iterations;
  AnalysisOptions options;
  options.smoothing_s = 0.0;  // the poses are exact: the motion-capture filter would round the turning point off
  const JointReport report = analyze_joint(joint_meta(joint, Protocol::flexion_passive), runs, options);
  const analysis::CorPath& helical = report.cor[3];
  const std::string label = case_of("segments", segments);
  double top = 0.0;
  for (double f : report.angles.at("flexion").flexion) top = std::max(top, f);
  r.metrics.push_back(compare_metric("max_flexion_deg", label, top / kDegToRad, one(p, "max_flexion_deg"), 1e-3, 0.0,
                                     "largest flexion recorded against the servo's turning point (nothing resists the turn)"));
  report_axes(helical, label, one(p, "tolerance_mm"), "groove's axis", r);
  r.metrics.push_back(compare_metric("cor_range_mm", label, report.cor_range[3].range_sagittal_m / kMm, 0.0, one(p, "tolerance_mm"), 1.0,
                                     "range of the helical-axis COR path in the sagittal plane [mm]"));
  r.metrics.push_back(compare_metric("valgus_varus_range_deg", label, report.valgus_range_rad / kDegToRad, 0.0, one(p, "tolerance_deg"), 1.0,
                                     "range of the valgus-varus angle over the sweep [deg]"));
  return r;
}

// --- hinge-agreement: the two models on the same hinge ----------------------------------------

// The spool's joint centre, valgus and internal rotation over flexion, on the rising half of a
// run's sweep (after settling and `skip_s` more).
struct HingeTrack {
  std::vector<double> flexion;
  std::vector<Eigen::Vector3d> centre;
  std::vector<double> valgus, internal;
};

HingeTrack hinge_track(const Joint& joint, const Run& run, double skip_s) {
  HingeTrack t;
  for (const State& s : run.recording.frames) {
    if (s.time_s < run.settle_end_s + skip_s - 1e-9) continue;
    const FlexionReading f = flexion_of(joint, s.bodies);
    if (!t.flexion.empty() && f.angle <= t.flexion.back()) {
      if (f.angle < t.flexion.back() - 5 * kDegToRad) break;  // past the turning point
      continue;
    }
    const Eigen::Isometry3d X_WA = s.bodies[static_cast<std::size_t>(joint.proximal)].X_WB * joint.X_PA;
    const Eigen::Isometry3d X_WF = s.bodies[static_cast<std::size_t>(joint.distal)].X_WB * joint.X_DF;
    const analysis::JointAngles a = analysis::joint_angles(X_WA.linear().transpose() * X_WF.linear(), joint.spec.anatomy.roles.side);
    t.flexion.push_back(f.angle);
    t.centre.push_back(s.bodies[static_cast<std::size_t>(joint.distal)].X_WB * joint.p_D_centre);
    t.valgus.push_back(a.valgus);
    t.internal.push_back(a.internal);
  }
  return t;
}

SceneResult hinge_agreement(const Params& p, Progress& progress) {
  SceneResult r;
  JointSpec spec = groove_spec("hinge-agreement", p);
  spec.passive.speed_rad_per_s = one(p, "speed_deg_per_s") * kDegToRad;
  const Joint eq_joint = build_joint(spec, progress);
  const std::vector<Run> eq = run_protocol(eq_joint, Protocol::flexion_passive, progress);
  for (const Run& run : eq)
    for (const RunSolve& solve : run.solves) r.steps += solve.iterations;
  spec.model = JointModel::dynamic;
  spec.dynamic.contact = DynamicContact::elastic_foundation;
  spec.dynamic.contact_damping_s = one(p, "contact_damping_s");
  spec.dynamic.solver.time_step_s = one(p, "time_step_s");
  const Joint dyn_joint = build_joint(spec, progress);
  const std::vector<Run> dyn = run_protocol(dyn_joint, Protocol::flexion_passive, progress);
  r.steps += static_cast<long>(std::lround((dyn[0].recording.frames.back().time_s) / spec.dynamic.solver.time_step_s));
  // The dynamic frames against the equilibrium's, interpolated at the same flexion; the first
  // 0.1 s of the sweep (the servo taking up its lag) and the last 5 deg before the turning point
  // (where it slows) are left out.
  const HingeTrack e = hinge_track(eq_joint, eq[0], 0.0), d = hinge_track(dyn_joint, dyn[0], 0.1);
  double centre = 0, valgus = 0, internal = 0;
  int compared = 0;
  for (std::size_t i = 0; i < d.flexion.size(); ++i) {
    const double f = d.flexion[i];
    if (f > spec.passive.max_flexion_rad - 5 * kDegToRad) break;
    const auto k = static_cast<std::size_t>(std::upper_bound(e.flexion.begin(), e.flexion.end(), f) - e.flexion.begin());
    if (k == 0 || k == e.flexion.size()) continue;
    const double t = (f - e.flexion[k - 1]) / (e.flexion[k] - e.flexion[k - 1]);
    centre = std::max(centre, (d.centre[i] - (e.centre[k - 1] + t * (e.centre[k] - e.centre[k - 1]))).norm());
    valgus = std::max(valgus, std::abs(d.valgus[i] - (e.valgus[k - 1] + t * (e.valgus[k] - e.valgus[k - 1]))));
    internal = std::max(internal, std::abs(d.internal[i] - (e.internal[k - 1] + t * (e.internal[k] - e.internal[k - 1]))));
    ++compared;
  }
  if (compared < 10) throw ProcessError("hinge-agreement: only " + std::to_string(compared) + " dynamic frames to compare (sweep further or slower)");
  const std::string label = case_of("time_step_s", spec.dynamic.solver.time_step_s);
  const std::string over = " over " + std::to_string(compared) + " dynamic frames of the rising sweep";
  r.metrics.push_back(compare_metric("centre_apart_mm", label, centre / kMm, 0.0, one(p, "tolerance_mm"), 1.0,
                                     "largest distance between the two models' joint centres at the same flexion [mm]" + over));
  r.metrics.push_back(compare_metric("valgus_apart_deg", label, valgus / kDegToRad, 0.0, one(p, "tolerance_deg"), 1.0,
                                     "largest valgus-varus difference at the same flexion [deg]" + over));
  r.metrics.push_back(compare_metric("internal_apart_deg", label, internal / kDegToRad, 0.0, one(p, "tolerance_deg"), 1.0,
                                     "largest internal-external rotation difference at the same flexion [deg]" + over));
  return r;
}

// --- ball-socket ----------------------------------------------------------------------------

SceneResult ball_socket(const Params& p, Progress& progress) {
  SceneResult r;
  const double R = one(p, "radius_mm") * kMm, c = one(p, "clearance_mm") * kMm;
  const int levels = static_cast<int>(std::lround(one(p, "sphere_levels")));
  const double m = one(p, "mass_kg"), F = m * kGravity + one(p, "load_N");
  auto socket = shared(mesh::bowl(R + c, levels));
  auto ball = shared(mesh::sphere(R, levels));
  JointSpec spec = two_bodies("ball-socket", socket, ball, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), p);
  for (BoneSpec& b : spec.anatomy.bones) b.cartilage_m = 0.5 * c;
  spec.anatomy.bones[1].mass_kg = m;
  spec.gravity_W = {0, -kGravity, 0};
  const Joint joint = build_joint(spec, progress);
  JointEnergy energy(joint);
  EnergyInputs in;
  in.loads = {Load{1, {0, -one(p, "load_N"), 0}, {0, 0, 0}, {0, 0, 0}, LoadFrame::world, {}}};
  in.servo_stiffness_Nm_per_rad = 20.0;
  in.servo_max_torque_Nm = 4.0;
  // Flexion by the servo, the centre free; a ball in a socket resists no turn, so valgus-varus
  // and internal rotation are held at zero (otherwise any turn would be an equilibrium).
  const double top = one(p, "max_flexion_deg") * kDegToRad, step = one(p, "flexion_step_deg") * kDegToRad;
  const int n = std::max(1, static_cast<int>(std::ceil(top / step)));
  std::vector<double> flexion;
  std::vector<Eigen::Isometry3d> X_AD;
  Eigen::VectorXd q = energy.initial();
  double spread = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  auto sweep = progress.step("ball-socket sweep");
  for (int k = 0; k <= n; ++k) {
    in.servo_target_rad = top * k / n;
    q = solve(energy, {0, 3, 4, 5}, in, spec.equilibrium, "ball-socket at " + std::to_string(in.servo_target_rad / kDegToRad) + " deg", r, q);
    const Eigen::Vector3d centre = q.segment<3>(3) * kMm;
    if (k == 0) first = centre;
    spread = std::max(spread, (centre - first).norm());
    flexion.push_back(q[0]);
    X_AD.push_back(joint.X_PA.inverse() * energy.poses(q)[1]);
  }
  analysis::CorOptions cor;
  cor.window_rad = one(p, "window_deg") * kDegToRad;
  const analysis::CorPath helical = analysis::cor_helical_axis(flexion, X_AD, cor);
  const std::string label = case_of("load_N", one(p, "load_N"));
  report_axes(helical, label, one(p, "tolerance_mm"), "socket's centre", r);
  r.metrics.push_back(compare_metric("centre_motion_mm", label, spread / kMm, 0.0, one(p, "tolerance_mm"), 1.0, "how far the ball's centre moves over the sweep [mm]"));
  // A uniform sink d of the ball compresses the layers by d cos(theta) over the hemisphere:
  // F = (K / h) d 2 pi R^2 / 3. What the model sees is shifted by the distance field's smoothing
  // (it reads the socket about spacing^2 / (3 R) nearer) and by the socket's flat facets.
  const double K = aggregate_modulus(spec.anatomy.bones[0].cartilage_modulus_Pa, spec.anatomy.bones[0].cartilage_poisson_ratio);
  Metric s = compare_metric("sink_mm", label, -first.y() / kMm, 3.0 * F * c / (2.0 * kPi * R * R * K) / kMm, 1.0, 0.0,
                            "how far below the socket's centre the ball's centre sits at 0 deg, against the elastic foundation on a hemisphere (the distance field's smoothing and the socket's facets lift the ball: reported, not judged)");
  s.informational = true, s.pass = true;
  r.metrics.push_back(s);
  return r;
}


// --- wrap-cylinder, wrap-sphere (the dynamic model's scenes, solved quasi-statically) -------

// A taut ligament's chain between two points fixed on the obstacle, its nodes the unknowns
// (equilibrium.wrap): its length at rest against the shortest path over the obstacle offset by
// the node radius. The moving bone the model needs is a small block far away, held; the chain's
// insertion is on it (a tissue needs two bones).
SceneResult wrap_scene(const Params& p, bool cylinder, Progress& progress) {
  SceneResult r;
  const double R = one(p, "radius_mm") * kMm, rn = one(p, "node_radius_mm") * kMm;
  const WrapGeometry g = wrap_geometry(cylinder, R, rn, one(p, "span_mm") * kMm, one(p, "offset_mm") * kMm, one(p, "rise_mm") * kMm);
  const double L = g.analytic_length(), tol = one(p, "tolerance_rel");
  const std::string what = std::string(cylinder ? "wrap-cylinder" : "wrap-sphere") + "-equilibrium";
  const int facets = static_cast<int>(std::lround(one(p, "facets")));
  const int levels = static_cast<int>(std::lround(one(p, "sphere_levels")));
  const double half = std::max(4 * R, std::abs(g.a.z() - g.b.z()) + 4 * R);
  auto obstacle = shared(cylinder ? mesh::cylinder(R, half, facets, std::max(2, static_cast<int>(std::ceil(2 * half / (kPi * R / facets * 4))))) : mesh::sphere(R, levels));
  const double s = 5 * kMm;
  auto block = shared(mesh::box({-s, -s, -s}, {s, s, s}));
  Plot conv{"convergence", what + ": length error against nodes", "nodes", "|length error| (relative)", true, true, {}};
  Series conv_series{"equilibrium", {}, {}};
  for (double nd : p.at("nodes")) {
    const int n = static_cast<int>(std::lround(nd));
    const std::string label = "nodes=" + std::to_string(n);
    auto step = progress.step(what + " " + label);
    JointSpec spec = two_bodies(what, obstacle, block, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, -1.0, 0), p);
    spec.gravity_W = Eigen::Vector3d::Zero();
    spec.equilibrium.wrap = true;
    spec.equilibrium.node_contact_stiffness_N_per_m = one(p, "node_contact_stiffness_N_per_m");
    spec.equilibrium.wrap_spacing_N_per_m = one(p, "wrap_spacing_N_per_m");
    spec.equilibrium.wrap_regularisation_N_per_m = one(p, "wrap_regularisation_N_per_m");
    TissueSpec chain;
    chain.name = "chain";
    chain.origin = {"fixed", g.a};
    chain.insertion = {"moving", g.b - Eigen::Vector3d(0, -1.0, 0)};  // the held block's frame: at g.b in the world
    // Start clear of the obstacle, as the dynamic scene does.
    const Eigen::Vector3d mid = 0.5 * (g.a + g.b);
    const Eigen::Vector3d side = cylinder || mid.norm() < 1e-9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d(mid.normalized());
    chain.via = {{"fixed", side * (g.rho + 0.5 * R)}};
    chain.segments = n + 1;
    chain.node_radius_m = rn;
    chain.node_mass_kg = 0.1;  // weightless here (no gravity); the dynamic model's check wants a mass
    chain.stiffness_N_per_m = one(p, "stiffness_N_per_m");
    chain.slack_length_m = one(p, "slack_ratio") * L;
    spec.anatomy.tissues = {chain};
    const Joint joint = build_joint(spec, progress);
    JointEnergy energy(joint);
    std::vector<int> nodes;
    for (const auto& [first, count] : energy.node_blocks())
      for (int k = 0; k < count; ++k) nodes.push_back(first + k);
    const EnergyInputs in;
    const Eigen::VectorXd q = solve(energy, nodes, in, spec.equilibrium, what + " " + label, r, energy.initial());
    const State st = energy.state(q, in, 0.0);
    const double length = st.tissues[0].length_m;
    for (Metric& m : wrap_metrics(g, label, n, "nodes", length, st.tissues[0].p_W_nodes, rn, tol)) r.metrics.push_back(std::move(m));
    conv_series.x.push_back(n), conv_series.y.push_back(std::max(1e-12, std::abs(length / L - 1)));
  }
  Series slope{"1/N^2", {}, {}, true, 7};
  if (!conv_series.x.empty())
    for (double n : conv_series.x) slope.x.push_back(n), slope.y.push_back(conv_series.y.front() * std::pow(conv_series.x.front() / n, 2));
  conv.series = {std::move(conv_series), std::move(slope)};
  r.plots.push_back(std::move(conv));
  return r;
}

}  // namespace

const std::vector<std::string>& equilibrium_scene_names() {
  static const std::vector<std::string> names{"sphere-layer",    "ligament-curve",           "torsion-pendulum",        "cylinder-groove",
                                              "ball-socket",     "wrap-cylinder-equilibrium", "wrap-sphere-equilibrium", "hinge-agreement"};
  return names;
}

bool is_equilibrium_scene(const std::string& scene) {
  const auto& n = equilibrium_scene_names();
  return std::find(n.begin(), n.end(), scene) != n.end();
}

std::vector<SceneParameter> equilibrium_scene_parameters(const std::string& scene) {
  std::vector<SceneParameter> p;
  double spacing_mm = 0.5;
  if (scene == "sphere-layer") {
    p = {{"radius_mm", {20}, "sphere radius", 1, 1000},
         {"layer_mm", {1}, "thickness of each of the two cartilage layers (sphere and block)", 0.01, 100},
         {"modulus_MPa", {10}, "Young's modulus of both layers", 1e-3, 1e5},
         {"poisson_ratio", {0.45}, "Poisson ratio of both layers", 0, 0.49},
         {"loads_N", {10, 30, 100}, "force pressing the sphere in, one case each", 1e-3, 1e5, true},
         {"law", {0, 1}, "contact law, one case each: 0 linear, 1 nonlinear", 0, 1, true},
         {"sphere_levels", {6}, "subdivisions of the icosphere (6: 81 920 faces, 0.35 mm edges at 20 mm)", 1, 8},
         {"tolerance_rel", {0.01}, "pass when |load - formula| / formula is at most this", 1e-9, 1}};
  } else if (scene == "ligament-curve") {
    p = {{"slack_length_mm", {30}, "ligament slack length", 1, 1000},
         {"stiffness_N_per_strain", {300}, "Blankevoort's k: force per unit strain beyond the toe", 1e-3, 1e7},
         {"toe_strain", {0.06}, "end of the toe region (0: a linear spring)", 0, 0.5},
         {"loads_N", {0.5, 2, 9, 20, 50}, "load hanging on the ligament, one case each", 1e-6, 1e6, true}};
  } else if (scene == "torsion-pendulum") {
    p = {{"length_mm", {200}, "pivot to the bob's centre of mass", 1, 1e4},
         {"mass_kg", {1}, "bob mass", 1e-6, 1e6},
         {"stiffness_Nm_per_rad", {5}, "torsion spring (above m g L keeps the balance unique)", 1e-6, 1e6},
         {"target_deg", {30, 60, 90, 120}, "the spring's rest angle, one case each", -180, 180, true},
         {"tolerance_rad", {1e-6}, "pass when |angle - balance| is at most this", 1e-15, 1}};
  } else if (scene == "cylinder-groove") {
    spacing_mm = 0.25;
    p = {{"radius_mm", {10}, "cylinder radius", 1, 100},
         {"clearance_mm", {0.5}, "groove radius minus cylinder radius (the two cartilage layers, half each)", 0.01, 10},
         {"segments", {256}, "facets around the cylinder and the groove", 16, 4096},
         {"mass_kg", {2}, "cylinder mass (gravity presses it into the groove)", 1e-3, 1e3},
         {"max_flexion_deg", {140}, "the servo sweeps 0 to this and back", 1, 170},
         {"flexion_step_deg", {2}, "one solved pose per this much flexion", 0.1, 10},
         {"tolerance_mm", {0.01}, "pass when the axis moves at most this", 1e-6, 10},
         {"tolerance_deg", {0.01}, "pass when valgus-varus moves at most this", 1e-6, 10}};
  } else if (scene == "ball-socket") {
    spacing_mm = 0.25;  // the field's O(spacing^2 / R) bias lifts the ball 8 um at 0.5 mm (docs/simulation.md)
    p = {{"radius_mm", {10}, "ball radius", 1, 100},
         {"clearance_mm", {0.5}, "socket radius minus ball radius (the two cartilage layers, half each)", 0.01, 10},
         {"sphere_levels", {6}, "subdivisions of the ball's and the socket's icospheres", 2, 8},
         {"mass_kg", {2}, "ball mass", 1e-3, 1e3},
         {"load_N", {50}, "force pressing the ball into the socket besides its weight", 0, 1e5},
         {"max_flexion_deg", {140}, "the servo turns the ball 0 to this", 1, 170},
         {"flexion_step_deg", {2}, "one solved pose per this much flexion", 0.1, 10},
         {"window_deg", {10}, "rotation between the poses of each finite helical axis", 1, 90},
         {"tolerance_mm", {0.01}, "pass when the axis and the centre move at most this", 1e-6, 10}};
  } else if (scene == "hinge-agreement") {
    p = {{"radius_mm", {10}, "spool radius", 1, 100},
         {"clearance_mm", {0.5}, "groove radius minus spool radius (the two cartilage layers, half each)", 0.01, 10},
         {"segments", {128}, "facets around the spool and the groove", 16, 4096},
         {"mass_kg", {2}, "spool mass (gravity presses it into the groove)", 1e-3, 1e3},
         {"max_flexion_deg", {60}, "the servo sweeps 0 to this and back", 10, 170},
         {"speed_deg_per_s", {45}, "the sweep's speed (slow: the dynamic model nearly at rest)", 0.1, 1000},
         {"flexion_step_deg", {2}, "equilibrium: one solved pose per this much flexion", 0.1, 10},
         {"time_step_s", {2.5e-4}, "dynamic: the step (it must resolve the stiff layers)", 1e-6, 0.01},
         {"contact_damping_s", {2e-4}, "dynamic: the elastic foundation's relaxation time", 0, 1},
         {"tolerance_mm", {0.5}, "pass when the joint centres are at most this far apart", 1e-9, 100},
         {"tolerance_deg", {1}, "pass when the angles are at most this far apart", 1e-9, 100}};
  } else if (scene == "wrap-cylinder-equilibrium" || scene == "wrap-sphere-equilibrium") {
    spacing_mm = 0.25;
    p = {{"radius_mm", {20}, "obstacle radius", 1, 1000},
         {"nodes", {5, 10, 20, 40}, "nodes in the chain, one case each (the error falls with it)", 1, 1000, true},
         {"node_radius_mm", {1}, "radius of each node", 0.01, 100},
         {"stiffness_N_per_m", {12.5}, "the whole chain's stiffness (the dynamic scene's 500 N/m per segment over 40 segments)", 1e-3, 1e7},
         {"slack_ratio", {0.5}, "slack length over the analytic path length (< 1 keeps the chain taut)", 0, 0.99},
         {"span_mm", {80}, "distance between the end points along x", 1, 1e4},
         {"offset_mm", {-10}, "end points' offset from the obstacle centre along y (as the dynamic scene)", -1e4, 1e4},
         {"rise_mm", {40}, "end points' separation along the obstacle axis z", -1e4, 1e4},
         {"facets", {256}, "wrap-cylinder: facets around the cylinder's mesh", 16, 4096},
         {"sphere_levels", {6}, "wrap-sphere: subdivisions of the sphere's icosphere", 2, 8},
         {"node_contact_stiffness_N_per_m", {1e6}, "equilibrium.node_contact_stiffness_N_per_m", 1, 1e12},
         {"wrap_spacing_N_per_m", {100}, "equilibrium.wrap_spacing_N_per_m", 0, 1e6},
         {"wrap_regularisation_N_per_m", {0.1}, "equilibrium.wrap_regularisation_N_per_m", 1e-6, 1e3},
         {"tolerance_rel", {0.01}, "pass when |length - analytic| / analytic is at most this (for 10 or more nodes)", 1e-6, 1}};
  } else {
    throw InputError("unknown equilibrium scene '" + scene + "'");
  }
  for (auto& s : solver_keys(spacing_mm)) p.push_back(s);
  return p;
}

SceneResult run_equilibrium_scene(const std::string& scene, const Params& parameters, Progress& progress) {
  SceneResult r;
  if (scene == "sphere-layer") r = sphere_layer(parameters, progress);
  else if (scene == "ligament-curve") r = ligament_curve(parameters, progress);
  else if (scene == "torsion-pendulum") r = torsion_pendulum(parameters, progress);
  else if (scene == "cylinder-groove") r = cylinder_groove(parameters, progress);
  else if (scene == "ball-socket") r = ball_socket(parameters, progress);
  else if (scene == "wrap-cylinder-equilibrium") r = wrap_scene(parameters, true, progress);
  else if (scene == "wrap-sphere-equilibrium") r = wrap_scene(parameters, false, progress);
  else if (scene == "hinge-agreement") r = hinge_agreement(parameters, progress);
  else throw InputError("unknown equilibrium scene '" + scene + "'");
  r.model = scene == "hinge-agreement" ? "equilibrium and dynamic" : "equilibrium";
  return r;
}

}  // namespace arthro::sim
