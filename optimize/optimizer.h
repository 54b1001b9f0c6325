#pragma once
// Bounded minimisation with NLopt (only optimizer.cpp includes nlopt.h), every
// evaluation logged and cached by its parameter values so a restarted run replays the cached
// ones and continues where it stopped. A failed evaluation gets a finite penalty and is logged;
// it never ends the run — except levenberg_marquardt's start point, which leaves it no residuals
// to step from (ProcessError).
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace arthro::optimize {

/// Local, derivative-free: bobyqa, cobyla, neldermead, sbplx. Local, gradient-based with
/// central-difference gradients (2 evaluations per parameter and gradient): slsqp, mma, lbfgs.
/// Global (followed by a local polish from the best point): direct_l, crs2, isres.
/// Least squares: levenberg_marquardt, on the objective's residual vector (Evaluation::residuals)
/// with a forward-difference Jacobian (one evaluation per parameter), projected onto the box.
struct OptimizerSettings {
  std::string algorithm = "bobyqa";
  std::string polish = "bobyqa";       ///< local method after a global one ("none": no polish)
  int max_evaluations = 200;           ///< over the global search and the polish together
  double max_time_s = 0.0;             ///< 0: no limit
  double x_tolerance = 1e-4;           ///< stop when a step changes every parameter by less than this fraction of its range
  double f_tolerance = 0.0;            ///< stop when the cost changes by less than this (0: off)
  double initial_step = 0.1;           ///< first step, fraction of each parameter's range
  double gradient_step = 1e-3;         ///< gradient-based methods: difference step, fraction of each parameter's range
  double global_fraction = 0.6;        ///< share of max_evaluations a global method may use
  std::uint64_t seed = 1;              ///< crs2 and isres draw random points
  double failure_penalty = 1e3;        ///< cost of an evaluation that failed
  int jobs = 0;                        ///< gradient-based methods: a gradient's evaluations run on this many threads (0: one per core)
};

/// "bobyqa" etc.: InputError naming the choices otherwise.
void check_algorithm(const std::string& name, bool allow_none = false);
bool is_global(const std::string& algorithm);
std::vector<std::string> algorithm_names();

/// One evaluation of the objective.
struct Evaluation {
  std::vector<double> x;
  double cost = 0.0;
  std::map<std::string, double> terms;  ///< cost terms and measured outputs, by name
  /// Residuals for least squares (levenberg_marquardt minimises their sum of squares); empty
  /// when the objective gives none, and for evaluations replayed from a history file.
  std::vector<double> residuals;
  bool ok = true;
  std::string error;                    ///< why it failed (ok == false)
  double time_s = 0.0;
  bool cached = false;                  ///< replayed from an earlier run
  std::string phase;                    ///< the algorithm that asked for it
};

/// The objective: cost and terms for x; throwing is a failed evaluation (penalised).
using Objective = std::function<Evaluation(const std::vector<double>& x)>;

/// Evaluations by the exact text of their parameter values.
class EvaluationCache {
 public:
  static std::string key(const std::vector<double>& x);
  const Evaluation* find(const std::vector<double>& x) const;
  void insert(const Evaluation& e);
  std::size_t size() const { return by_key_.size(); }

 private:
  std::map<std::string, Evaluation> by_key_;
};

struct OptimizerResult {
  std::vector<double> x;       ///< best point found
  double cost = 0.0;
  int evaluations = 0;         ///< objective calls including cached ones
  int cached = 0, failed = 0;
  std::string stop_reason;     ///< NLopt's, in words
  double time_s = 0.0;
  /// levenberg_marquardt: the singular values of the residuals' Jacobian at the point returned,
  /// per full range of each parameter, largest first, and the right singular vector of the
  /// smallest (the parameter combination, in fractions of each range, that the residuals see
  /// least: a near-zero value means the objective does not identify it).
  std::vector<double> jacobian_singular_values, weakest_direction;
};

/// Minimises `objective` over [lower, upper] from x0 (clamped into the bounds). levenberg_marquardt
/// returns its last accepted point (the least sum of squared residuals found by its steps; its
/// Jacobian's points are not candidates). `on_evaluation`
/// sees every evaluation in order (for the history log). InputError for bad bounds or settings.
OptimizerResult minimize(const Objective& objective, const std::vector<double>& x0, const std::vector<double>& lower,
                         const std::vector<double>& upper, const OptimizerSettings& settings, EvaluationCache& cache,
                         const std::function<void(const Evaluation&)>& on_evaluation = {});

}  // namespace arthro::optimize
