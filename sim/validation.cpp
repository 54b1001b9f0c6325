#include "sim/validation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <sstream>

#include "common/error.h"
#include "common/units.h"
#include "sim/equilibrium_scenes.h"
#include "sim/wrap_geometry.h"
#include "sim/world.h"

namespace arthro::sim {

namespace {

using Params = std::map<std::string, std::vector<double>>;

constexpr double kG = 9.81;

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Solver keys every scene takes.
std::vector<SceneParameter> solver_parameters(double time_step_s) {
  return {
      {"time_step_s", {time_step_s}, "fixed engine time step [s]", 1e-6, 0.05},
      {"iterations", {50}, "constraint solver iterations per step", 1, 10000},
      {"split_impulse", {1}, "1: split impulse for every penetration (no energy gain); 0: Bullet's default Baumgarte correction", 0, 1},
      {"length_scale", {100}, "Bullet length units per metre (results agree from 10 to 1000)", 1e-3, 1e3},
      {"margin_mm", {0.1}, "collision margin of every shape (boxes and cylinders keep their outer size)", 0, 10},
  };
}

std::vector<SceneParameter> parameters_of(const std::string& scene) {
  std::vector<SceneParameter> p;
  if (scene == "mass-spring") {
    p = {{"mass_kg", {25}, "hanging mass", 1e-6, 1e6},
         {"stiffness_N_per_m", {100}, "spring stiffness", 1e-6, 1e9},
         {"damping_Ns_per_m", {0, 10, 20, 50, 100}, "viscous damping, one case each", 0, 1e9, true},
         {"amplitude_mm", {100}, "initial displacement from equilibrium (below the static stretch m g / k)", 1e-3, 1e6},
         {"periods", {10}, "simulated undamped periods", 1, 1000}};
  } else if (scene == "restitution") {
    p = {{"restitution", {0, 0.5, 1}, "ball restitution (the ground's is 1; Bullet multiplies them), one case each", 0, 1, true},
         {"drop_height_mm", {1000}, "gap between ball and ground at release", 1, 1e5},
         {"radius_mm", {50}, "ball radius", 0.1, 1e4},
         {"mass_kg", {1}, "ball mass", 1e-6, 1e6},
         {"bounces", {10}, "bounces to follow", 1, 100}};
  } else if (scene == "incline") {
    p = {{"incline_deg", {30}, "slope angle", 0, 80},
         {"friction", {0, 0.3, 0.8}, "block friction coefficient (the slope's is 1; Bullet multiplies them), one case each", 0, 10, true},
         {"mass_kg", {1}, "block mass", 1e-6, 1e6},
         {"duration_s", {1}, "simulated time per case", 0.1, 100}};
  } else if (scene == "wrap-cylinder" || scene == "wrap-sphere") {
    p = {{"radius_mm", {20}, "obstacle radius", 1, 1000},
         {"segments", {5, 10, 20, 40}, "spheres in the chain, one case each (the error falls with it)", 1, 1000, true},
         {"node_radius_mm", {1}, "radius of each sphere", 0.01, 100},
         {"segment_mass_kg", {0.1}, "mass of each sphere (thesis: 0.1 kg)", 1e-6, 100},
         {"segment_stiffness_N_per_m", {500}, "stiffness of each spring between spheres (thesis: 500 N/m)", 1e-3, 1e7},
         {"segment_damping_Ns_per_m", {5}, "damping of each spring (damps stretching only)", 0, 1e6},
         {"node_damping", {0.99}, "fraction of each sphere's velocity lost per second (damps the chain's sideways swing)", 0, 0.999999},
         {"slack_ratio", {0.5}, "slack length over the analytic path length (< 1 keeps the chain taut)", 0, 0.99},
         {"span_mm", {80}, "distance between the end points along x", 1, 1e4},
         {"offset_mm", {-10}, "end points' offset from the obstacle centre along y (the cylinder chain wraps over +y, about 90 degrees by default; the sphere chain along the shorter great circle)", -1e4, 1e4},
         {"rise_mm", {40}, "end points' separation along the obstacle axis z", -1e4, 1e4},
         {"settle_s", {3}, "simulated settling time", 0.1, 100},
         {"tolerance_rel", {0.01}, "pass when |length - analytic| / analytic is at most this (for 10 or more segments)", 1e-6, 1}};
  } else if (is_equilibrium_scene(scene)) {
    return equilibrium_scene_parameters(scene);
  } else {
    std::string names;
    for (const auto& n : scene_names()) names += n + ", ";
    throw InputError("unknown validation scene '" + scene + "' (scenes: " + names + "all)");
  }
  for (auto& s : solver_parameters(1e-3)) p.push_back(s);
  return p;
}

Params resolve(const std::string& scene, const Params& overrides) {
  Params out;
  const auto defs = parameters_of(scene);
  for (const auto& d : defs) out[d.key] = d.defaults;
  for (const auto& [key, values] : overrides) {
    const auto it = std::find_if(defs.begin(), defs.end(), [&](const SceneParameter& d) { return d.key == key; });
    if (it == defs.end()) {
      std::string known;
      for (const auto& d : defs) known += (known.empty() ? "" : ", ") + d.key;
      throw InputError("--set " + key + ": scene '" + scene + "' has no such key (keys: " + known + ")");
    }
    if (values.empty()) throw InputError("--set " + key + ": no value");
    if (values.size() > 1 && !it->list) throw InputError("--set " + key + ": takes one value, not a list");
    for (double v : values)
      if (!(v >= it->lo && v <= it->hi)) throw InputError("--set " + key + "=" + fmt(v) + ": must be in [" + fmt(it->lo) + ", " + fmt(it->hi) + "]");
    out[key] = values;
  }
  return out;
}

double one(const Params& p, const std::string& key) { return p.at(key).front(); }

// Every shape of a scene model gets the scene's margin.
Model with_margin(Model m, const Params& p) {
  for (auto& b : m.bodies) b.shape.margin_m = one(p, "margin_mm") * 1e-3;
  return m;
}

SolverSettings solver_from(const Params& p) {
  SolverSettings s;
  s.time_step_s = one(p, "time_step_s");
  s.iterations = static_cast<int>(std::lround(one(p, "iterations")));
  s.split_impulse = one(p, "split_impulse") >= 0.5;
  s.length_scale = one(p, "length_scale");
  return s;
}

// Runs a model, calling `frame` with each state (every step).
long run(const Model& model, double duration_s, const std::function<bool(const State&)>& frame) {
  World world(model);
  const long steps = std::lround(duration_s / model.solver.time_step_s);
  frame(world.state());
  long i = 0;
  for (; i < steps; ++i) {
    world.step();
    if (!frame(world.state())) return i + 1;
  }
  return i;
}

Body free_sphere(const std::string& name, double radius, double mass) {
  Body b;
  b.name = name;
  b.shape.kind = ShapeKind::sphere;
  b.shape.radius_m = radius;
  b.mass_kg = mass;
  b.I_com_B = Eigen::Matrix3d::Identity() * 0.4 * mass * radius * radius;
  return b;
}

// Keeps plots small: at most ~2000 points per series.
void thin(Series& s) {
  const std::size_t n = s.x.size();
  if (n <= 2000) return;
  const std::size_t every = (n + 1999) / 2000;
  Series t = s;
  t.x.clear(), t.y.clear();
  for (std::size_t i = 0; i < n; i += every) t.x.push_back(s.x[i]), t.y.push_back(s.y[i]);
  s = std::move(t);
}

// --- mass-spring ----------------------------------------------------------------------------

struct Oscillator {
  double m, k, c, x0;
  double omega0() const { return std::sqrt(k / m); }
  double zeta() const { return c / (2.0 * std::sqrt(k * m)); }
  /// Displacement from equilibrium for x(0) = x0, v(0) = 0.
  double x(double t) const {
    const double w0 = omega0(), z = zeta();
    if (std::abs(z - 1.0) < 1e-9) return x0 * std::exp(-w0 * t) * (1.0 + w0 * t);
    if (z < 1.0) {
      const double wd = w0 * std::sqrt(1.0 - z * z);
      return x0 * std::exp(-z * w0 * t) * (std::cos(wd * t) + z * w0 / wd * std::sin(wd * t));
    }
    const double q = std::sqrt(z * z - 1.0);
    const double r1 = -w0 * (z - q), r2 = -w0 * (z + q);
    return x0 * (r2 * std::exp(r1 * t) - r1 * std::exp(r2 * t)) / (r2 - r1);
  }
};

SceneResult mass_spring(const Params& p, Progress& progress) {
  SceneResult r;
  const double m = one(p, "mass_kg"), k = one(p, "stiffness_N_per_m"), x0 = one(p, "amplitude_mm") * 1e-3;
  const double static_stretch = m * kG / k;
  if (x0 >= static_stretch)
    throw InputError("--set amplitude_mm=" + fmt(x0 * 1e3) + ": must be below the static stretch m g / k = " + fmt(static_stretch * 1e3) +
                     " mm, or the tension-only spring goes slack");
  const double T0 = 2.0 * kPi * std::sqrt(m / k);
  const double duration = one(p, "periods") * T0;
  Plot pos{"position", "mass-spring: displacement from equilibrium", "time [s]", "displacement [mm]", false, false, {}};

  for (double c : p.at("damping_Ns_per_m")) {
    auto step = progress.step("mass-spring C=" + fmt(c));
    const Oscillator osc{m, k, c, x0};
    const std::string label = "damping_Ns_per_m=" + fmt(c);
    // The mass hangs from a world point on a spring (a tissue without nodes), under gravity.
    Model model;
    model.solver = solver_from(p);
    model.gravity_W = {0, 0, -kG};
    const double slack = 0.5;
    const double z_eq = -(slack + static_stretch);
    Body mass = free_sphere("mass", 0.05, m);
    mass.X_WB.translation() = Eigen::Vector3d(0, 0, z_eq - x0);
    model.bodies.push_back(mass);
    Tissue spring;
    spring.name = "spring";
    spring.origin = {-1, Eigen::Vector3d::Zero()};
    spring.insertion = {0, Eigen::Vector3d::Zero()};
    spring.stiffness_N_per_m = k;
    spring.damping_Ns_per_m = c;
    spring.slack_length_m = slack;
    spring.overstretch_limit = 0;
    model.tissues.push_back(spring);

    std::vector<double> ts, xs, es;
    r.steps += run(with_margin(model, p), duration, [&](const State& s) {
      const double x = -(s.bodies[0].X_WB.translation().z() - z_eq);  // positive = below equilibrium, like x0
      ts.push_back(s.time_s);
      xs.push_back(x);
      es.push_back(0.5 * m * s.bodies[0].v_W_com.squaredNorm() + 0.5 * k * x * x);
      return true;
    });
    r.sim_seconds += duration;

    // Trajectory: largest deviation from the analytic solution over 5 periods, relative to x0.
    double err5 = 0, overshoot = 0;
    for (std::size_t i = 0; i < ts.size(); ++i) {
      if (ts[i] <= 5 * T0 + 1e-12) err5 = std::max(err5, std::abs(xs[i] - osc.x(ts[i])));
      overshoot = std::max(overshoot, -xs[i]);
    }
    const double zeta = osc.zeta();
    if (zeta < 1.0 - 1e-9) {
      // Period from zero crossings (linearly interpolated) while the envelope is above 1e-4 x0.
      std::vector<double> crossings;
      for (std::size_t i = 1; i < ts.size(); ++i) {
        if (x0 * std::exp(-zeta * osc.omega0() * ts[i]) < 1e-4 * x0) break;
        if ((xs[i - 1] < 0) != (xs[i] < 0)) crossings.push_back(ts[i - 1] + (ts[i] - ts[i - 1]) * xs[i - 1] / (xs[i - 1] - xs[i]));
      }
      if (crossings.size() >= 3) {
        const double period = 2.0 * (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
        const double Td = 2.0 * kPi / (osc.omega0() * std::sqrt(1.0 - zeta * zeta));
        r.metrics.push_back(compare_metric("period_s", label, period, Td, 1e-3));
      }
    } else {
      r.metrics.push_back(compare_metric("overshoot_mm", label, overshoot * 1e3, 0.0, 1e-3, x0 * 1e3, "relative to the amplitude; critical and overdamped motion never crosses equilibrium"));
    }
    r.metrics.push_back(compare_metric("trajectory_error_5_periods_mm", label, err5 * 1e3, 0.0, 0.01, x0 * 1e3, "largest |x - x_analytic| over 5 periods, relative to the amplitude"));
    if (c == 0.0) {
      double drift = 0;
      for (std::size_t i = 0; i < ts.size() && ts[i] <= 10 * T0 + 1e-12; ++i) drift = std::max(drift, std::abs(es[i] - es[0]) / es[0]);
      r.metrics.push_back(compare_metric("energy_drift_10_periods", label, drift, 0.0, 5e-3, 1.0, "largest |E - E0| / E0 over 10 periods"));
    }
    const int colour = static_cast<int>(pos.series.size() / 2);
    Series sim{"C=" + fmt(c) + " simulated", {}, {}, false, colour}, ana{"C=" + fmt(c) + " analytic", {}, {}, true, colour};
    for (std::size_t i = 0; i < ts.size(); ++i) {
      sim.x.push_back(ts[i]), sim.y.push_back(xs[i] * 1e3);
      ana.x.push_back(ts[i]), ana.y.push_back(osc.x(ts[i]) * 1e3);
    }
    thin(sim), thin(ana);
    pos.series.push_back(std::move(sim));
    pos.series.push_back(std::move(ana));
  }
  r.plots.push_back(std::move(pos));
  return r;
}

// --- restitution ----------------------------------------------------------------------------

SceneResult restitution(const Params& p, Progress& progress) {
  SceneResult r;
  const double h0 = one(p, "drop_height_mm") * 1e-3, radius = one(p, "radius_mm") * 1e-3, mass = one(p, "mass_kg");
  const int bounces = static_cast<int>(std::lround(one(p, "bounces")));
  Plot height{"height", "restitution: ball height above contact", "time [s]", "height [mm]", false, false, {}};
  for (double eps : p.at("restitution")) {
    auto step = progress.step("restitution e=" + fmt(eps));
    const std::string label = "restitution=" + fmt(eps);
    Model model;
    model.solver = solver_from(p);
    model.gravity_W = {0, 0, -kG};
    Body ground;
    ground.name = "ground";
    ground.fixed = true;
    ground.shape.kind = ShapeKind::plane;
    ground.material.restitution = 1.0;
    model.bodies.push_back(ground);
    Body ball = free_sphere("ball", radius, mass);
    ball.material.restitution = eps;
    ball.X_WB.translation() = Eigen::Vector3d(0, 0, radius + h0);
    model.bodies.push_back(ball);

    // Apexes (local maxima of height): the ratio of successive apex heights is the square of
    // the separation / approach speed ratio of the bounce between them.
    std::vector<double> apex;
    double prev_z = h0, prev_v = 0, t_last = 0;
    Series series{label, {}, {}};
    const double flight = 2 * std::sqrt(2 * h0 / kG);
    const double duration = std::max(2.0, (bounces + 1.2) * flight);
    r.steps += run(with_margin(model, p), duration, [&](const State& s) {
      const double z = s.bodies[1].X_WB.translation().z() - radius;
      const double v = s.bodies[1].v_W_com.z();
      if (s.time_s > 0 && prev_v > 0 && v <= 0) apex.push_back(std::max(prev_z, z));
      series.x.push_back(s.time_s), series.y.push_back(z * 1e3);
      prev_z = z, prev_v = v, t_last = s.time_s;
      return static_cast<int>(apex.size()) < bounces;
    });
    r.sim_seconds += t_last;
    // A bounce too small to rise 1 % of the drop height (or below the restitution threshold)
    // counts as a rebound of 0.
    std::vector<double> heights{h0};
    for (double a : apex) heights.push_back(a);
    double worst = eps, worst_err = -1;
    int counted = 0;
    for (std::size_t b = 1; b < heights.size() && static_cast<int>(b) <= bounces; ++b) {
      if (heights[b - 1] < 0.01 * h0) break;
      const double ratio = heights[b] > 0 ? std::sqrt(heights[b] / heights[b - 1]) : 0.0;
      ++counted;
      if (std::abs(ratio - eps) > worst_err) worst_err = std::abs(ratio - eps), worst = ratio;
    }
    if (counted == 0) worst = 0.0;  // no rebound at all: separation speed 0
    Metric ratio = compare_metric("speed_ratio_worst", label, worst, eps, 0.02, 1.0, "separation / approach speed of the bounce farthest from e (absolute error)");
    ratio.note += "; bounces counted: " + std::to_string(std::max(counted, 1));
    r.metrics.push_back(ratio);
    if (eps == 1.0) {
      double drift = 0;
      for (std::size_t b = 1; b < heights.size(); ++b) drift = std::max(drift, std::abs(heights[b] - h0));
      r.metrics.push_back(compare_metric("apex_height_change_mm", label, drift * 1e3, 0.0, 0.01, h0 * 1e3,
                                  "largest |apex - drop height| over " + std::to_string(heights.size() - 1) + " bounces, relative to the drop height"));
    }
    thin(series);
    height.series.push_back(std::move(series));
  }
  r.plots.push_back(std::move(height));
  return r;
}

// --- incline --------------------------------------------------------------------------------

SceneResult incline(const Params& p, Progress& progress) {
  SceneResult r;
  const double theta = one(p, "incline_deg") * kDegToRad, mass = one(p, "mass_kg"), duration = one(p, "duration_s");
  const Eigen::Matrix3d R = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d down = R * Eigen::Vector3d::UnitX(), normal = R * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d half_slope(6, 1, 0.1), half_block(0.1, 0.1, 0.02);
  Plot travel{"travel", "incline: distance slid down the slope", "time [s]", "distance [mm]", false, false, {}};
  for (double mu : p.at("friction")) {
    auto step = progress.step("incline mu=" + fmt(mu));
    const std::string label = "friction=" + fmt(mu);
    Model model;
    model.solver = solver_from(p);
    model.gravity_W = {0, 0, -kG};
    Body slope;
    slope.name = "slope";
    slope.fixed = true;
    slope.shape.kind = ShapeKind::box;
    slope.shape.half_extents_m = half_slope;
    slope.material.friction = 1.0;
    slope.X_WB.linear() = R;
    model.bodies.push_back(slope);
    Body block;
    block.name = "block";
    block.shape.kind = ShapeKind::box;
    block.shape.half_extents_m = half_block;
    block.mass_kg = mass;
    const Eigen::Vector3d e = 2.0 * half_block;
    block.I_com_B = mass / 12.0 * Eigen::Vector3d(e.y() * e.y() + e.z() * e.z(), e.x() * e.x() + e.z() * e.z(), e.x() * e.x() + e.y() * e.y()).asDiagonal();
    block.material.friction = mu;
    block.X_WB.linear() = R;
    block.X_WB.translation() = normal * (half_slope.z() + half_block.z()) - down * (half_slope.x() - 0.5);
    model.bodies.push_back(block);

    std::vector<double> ts, ss;
    const Eigen::Vector3d start = block.X_WB.translation();
    r.steps += run(with_margin(model, p), duration, [&](const State& s) {
      ts.push_back(s.time_s);
      ss.push_back((s.bodies[1].X_WB.translation() - start).dot(down));
      return true;
    });
    r.sim_seconds += duration;
    const bool slides = std::tan(theta) > mu;
    const double expected = slides ? kG * (std::sin(theta) - mu * std::cos(theta)) : 0.0;
    if (slides) {
      // Least-squares s = s0 + v0 t + a t^2 / 2 over the run after the first 20 ms.
      Eigen::MatrixXd A(0, 3);
      std::vector<std::array<double, 3>> rows;
      std::vector<double> rhs;
      for (std::size_t i = 0; i < ts.size(); ++i)
        if (ts[i] >= 0.02) rows.push_back({1.0, ts[i], 0.5 * ts[i] * ts[i]}), rhs.push_back(ss[i]);
      A.resize(static_cast<Eigen::Index>(rows.size()), 3);
      Eigen::VectorXd b(static_cast<Eigen::Index>(rows.size()));
      for (std::size_t i = 0; i < rows.size(); ++i) A.row(static_cast<Eigen::Index>(i)) << rows[i][0], rows[i][1], rows[i][2], b(static_cast<Eigen::Index>(i)) = rhs[i];
      const Eigen::Vector3d fit = A.colPivHouseholderQr().solve(b);
      r.metrics.push_back(compare_metric("acceleration_m_per_s2", label, fit(2), expected, mu == 0.0 ? 5e-3 : 1e-2));
    } else {
      const double slid = std::abs(ss.back());
      r.metrics.push_back(compare_metric("slide_distance_mm", label, slid * 1e3, 0.0, 1e-3, 1e3 * 0.5 * kG * std::sin(theta) * duration * duration,
                                  "tan(incline) < friction: the block must stick; relative to the frictionless slide"));
    }
    Series series{label, {}, {}};
    for (std::size_t i = 0; i < ts.size(); ++i) series.x.push_back(ts[i]), series.y.push_back(ss[i] * 1e3);
    thin(series);
    travel.series.push_back(std::move(series));
  }
  r.plots.push_back(std::move(travel));
  return r;
}

// --- wrapping -------------------------------------------------------------------------------

SceneResult wrap(const Params& p, bool cylinder, Progress& progress) {
  SceneResult r;
  const double R = one(p, "radius_mm") * 1e-3, rn = one(p, "node_radius_mm") * 1e-3;
  const WrapGeometry g = wrap_geometry(cylinder, R, rn, one(p, "span_mm") * 1e-3, one(p, "offset_mm") * 1e-3, one(p, "rise_mm") * 1e-3);
  const double L = g.analytic_length();
  const double tol = one(p, "tolerance_rel");
  const std::string what = cylinder ? "wrap-cylinder" : "wrap-sphere";

  Plot settle{"length", what + ": chain length while settling", "time [s]", "length / analytic - 1", false, false, {}};
  Plot conv{"convergence", what + ": length error against segments", "segments", "|length error| (relative)", true, true, {}};
  Series conv_series{"simulated", {}, {}};
  for (double nd : p.at("segments")) {
    const int n = static_cast<int>(std::lround(nd));
    auto step = progress.step(what + " N=" + std::to_string(n));
    const std::string label = "segments=" + std::to_string(n);
    Model model;
    model.solver = solver_from(p);
    model.gravity_W = Eigen::Vector3d::Zero();
    Body obstacle;
    obstacle.name = cylinder ? "cylinder" : "sphere";
    obstacle.fixed = true;
    obstacle.shape.kind = cylinder ? ShapeKind::cylinder : ShapeKind::sphere;
    obstacle.shape.radius_m = R;
    obstacle.shape.half_extents_m = Eigen::Vector3d(R, R, std::max(4 * R, std::abs(g.b.z() - g.a.z()) + 4 * R));
    model.bodies.push_back(obstacle);
    Tissue chain;
    chain.name = "chain";
    chain.origin = {-1, g.a};
    chain.insertion = {-1, g.b};
    // Start clear of the obstacle: over +y around the cylinder, and towards the chord's
    // midpoint (the shorter great-circle arc) on the sphere.
    const Eigen::Vector3d mid = 0.5 * (g.a + g.b);
    const Eigen::Vector3d side = cylinder || mid.norm() < 1e-9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d(mid.normalized());
    chain.via = {{-1, side * (g.rho + 0.5 * R)}};
    chain.nodes = n;
    chain.node_radius_m = rn;
    chain.node_mass_kg = one(p, "segment_mass_kg");
    chain.node_damping = one(p, "node_damping");
    chain.stiffness_N_per_m = one(p, "segment_stiffness_N_per_m") / (n + 1);
    chain.damping_Ns_per_m = one(p, "segment_damping_Ns_per_m") / (n + 1);
    chain.slack_length_m = one(p, "slack_ratio") * L;
    chain.overstretch_limit = 0;
    model.tissues.push_back(chain);

    Series series{label, {}, {}};
    State last;
    const double duration = one(p, "settle_s");
    r.steps += run(with_margin(model, p), duration, [&](const State& s) {
      series.x.push_back(s.time_s), series.y.push_back(s.tissues[0].length_m / L - 1);
      last = s;
      return true;
    });
    r.sim_seconds += duration;
    const double length = last.tissues[0].length_m;
    for (Metric& m : wrap_metrics(g, label, n, "segments", length, last.tissues[0].p_W_nodes, rn, tol)) r.metrics.push_back(std::move(m));
    conv_series.x.push_back(n), conv_series.y.push_back(std::max(1e-9, std::abs(length / L - 1)));
    thin(series);
    settle.series.push_back(std::move(series));
  }
  // Reference slope: 1/N^2 through the first point.
  Series slope{"1/N^2", {}, {}, true, 7};
  if (!conv_series.x.empty())
    for (double n : conv_series.x) slope.x.push_back(n), slope.y.push_back(conv_series.y.front() * std::pow(conv_series.x.front() / n, 2));
  conv.series.push_back(std::move(conv_series));
  conv.series.push_back(std::move(slope));
  r.plots.push_back(std::move(settle));
  r.plots.push_back(std::move(conv));
  return r;
}

}  // namespace

Metric compare_metric(std::string name, std::string case_label, double value, double expected, double tolerance, double scale, std::string note) {
  Metric m;
  m.name = std::move(name);
  m.case_label = std::move(case_label);
  m.value = value;
  m.expected = expected;
  const double s = scale > 0.0 ? scale : std::abs(expected);
  m.error_rel = s > 0.0 ? std::abs(value - expected) / s : std::abs(value - expected);
  m.tolerance = tolerance;
  m.pass = m.error_rel <= tolerance;
  m.note = std::move(note);
  return m;
}

bool SceneResult::pass() const {
  return std::all_of(metrics.begin(), metrics.end(), [](const Metric& m) { return m.pass; });
}

const std::vector<std::string>& scene_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n{"mass-spring", "restitution", "incline", "wrap-cylinder", "wrap-sphere"};
    for (const auto& e : equilibrium_scene_names()) n.push_back(e);
    return n;
  }();
  return names;
}

std::vector<SceneParameter> scene_parameters(const std::string& scene) { return parameters_of(scene); }

SceneResult run_scene(const std::string& scene, const Params& overrides, Progress& progress) {
  const Params p = resolve(scene, overrides);
  SceneResult r;
  if (is_equilibrium_scene(scene)) r = run_equilibrium_scene(scene, p, progress);
  else if (scene == "mass-spring") r = mass_spring(p, progress);
  else if (scene == "restitution") r = restitution(p, progress);
  else if (scene == "incline") r = incline(p, progress);
  else if (scene == "wrap-cylinder") r = wrap(p, true, progress);
  else if (scene == "wrap-sphere") r = wrap(p, false, progress);
  else throw InputError("unknown validation scene '" + scene + "'");
  r.name = scene;
  r.parameters = p;
  return r;
}

}  // namespace arthro::sim
