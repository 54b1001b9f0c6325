#pragma once
// Validation scenes with analytic solutions. The engine's (thesis section 3.5): mass-spring,
// restitution, incline, wrap-cylinder, wrap-sphere, each run by the real engine (sim::World) on
// a small model; the equilibrium model's (sim/equilibrium_scenes.h): sphere-layer,
// ligament-curve, torsion-pendulum, cylinder-groove, ball-socket. Each compares what the model gave with
// the exact solution for the parameters actually used, so an override is checked against its
// own analytic value.
#include <map>
#include <string>
#include <vector>

#include "common/plot.h"
#include "common/progress.h"

namespace arthro::sim {

/// One compared quantity. error_rel = |value - expected| / scale, scale being |expected| or,
/// where the expected value is 0, the quantity's natural size (named in `note`).
struct Metric {
  std::string name;        ///< snake_case with unit, e.g. "period_s"
  std::string case_label;  ///< which parameter case, e.g. "damping_Ns_per_m=10"
  double value = 0.0;
  double expected = 0.0;
  double error_rel = 0.0;
  double tolerance = 0.0;  ///< pass when error_rel <= tolerance
  bool pass = false;
  bool informational = false;  ///< reported, not part of the scene's pass/fail (e.g. convergence)
  std::string note;
};

struct SceneResult {
  std::string name;
  std::map<std::string, std::vector<double>> parameters;  ///< what was used
  std::vector<Metric> metrics;
  std::vector<Plot> plots;
  std::string model = "dynamic";  ///< the engine's scenes (Bullet) or the equilibrium model's
  double sim_seconds = 0.0;   ///< simulated time, all cases (dynamic)
  long steps = 0;             ///< engine steps (dynamic) or Newton iterations (equilibrium), all cases
  bool pass() const;
};

/// A key a scene accepts: its default (a list where the scene runs several cases) and meaning.
struct SceneParameter {
  std::string key;
  std::vector<double> defaults;
  std::string doc;
  double lo, hi;
  bool list = false;  ///< accepts a comma-separated list of cases
};

/// The metric comparing `value` with `expected`: error_rel = |value - expected| / scale, scale
/// being |expected| when `scale` is 0; pass when error_rel <= tolerance.
Metric compare_metric(std::string name, std::string case_label, double value, double expected, double tolerance, double scale = 0.0, std::string note = "");

/// The engine's scenes "mass-spring", "restitution", "incline", "wrap-cylinder", "wrap-sphere",
/// then the equilibrium model's "sphere-layer", "ligament-curve", "torsion-pendulum",
/// "cylinder-groove", "ball-socket" (sim/equilibrium_scenes.h).
const std::vector<std::string>& scene_names();
/// The scene's keys. InputError for an unknown scene.
std::vector<SceneParameter> scene_parameters(const std::string& scene);

/// Runs a scene with overrides (key -> values; a list key takes several). InputError for an
/// unknown scene, unknown key or a value out of range; ProcessError if the engine diverges.
SceneResult run_scene(const std::string& scene, const std::map<std::string, std::vector<double>>& overrides, Progress& progress);

}  // namespace arthro::sim
