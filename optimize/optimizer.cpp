#include "optimize/optimizer.h"

#include <nlopt.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <optional>

#include "common/error.h"
#include "common/number_text.h"
#include "common/parallel.h"

namespace arthro::optimize {

namespace {

struct AlgorithmName {
  const char* name;
  nlopt_algorithm id;
  bool global;
  bool gradient = false;  ///< needs dcost/dx: central differences of the objective
};

constexpr AlgorithmName kAlgorithms[] = {
    {"bobyqa", NLOPT_LN_BOBYQA, false},        {"cobyla", NLOPT_LN_COBYLA, false}, {"neldermead", NLOPT_LN_NELDERMEAD, false},
    {"sbplx", NLOPT_LN_SBPLX, false},          {"slsqp", NLOPT_LD_SLSQP, false, true}, {"mma", NLOPT_LD_MMA, false, true},
    {"lbfgs", NLOPT_LD_LBFGS, false, true},    {"direct_l", NLOPT_GN_DIRECT_L, true}, {"crs2", NLOPT_GN_CRS2_LM, true},
    {"isres", NLOPT_GN_ISRES, true},
};

// Not an NLopt method: Levenberg-Marquardt on the objective's residuals (run_least_squares).
constexpr const char* kLeastSquares = "levenberg_marquardt";

const AlgorithmName* find_algorithm(const std::string& name) {
  for (const AlgorithmName& a : kAlgorithms)
    if (name == a.name) return &a;
  return nullptr;
}

std::string result_text(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "success";
    case NLOPT_STOPVAL_REACHED: return "cost reached the stop value";
    case NLOPT_FTOL_REACHED: return "cost change below f_tolerance";
    case NLOPT_XTOL_REACHED: return "step below x_tolerance";
    case NLOPT_MAXEVAL_REACHED: return "max_evaluations reached";
    case NLOPT_MAXTIME_REACHED: return "max_time_s reached";
    case NLOPT_FAILURE: return "NLopt failure";
    case NLOPT_INVALID_ARGS: return "NLopt: invalid arguments";
    case NLOPT_OUT_OF_MEMORY: return "NLopt: out of memory";
    case NLOPT_ROUNDOFF_LIMITED: return "stopped by roundoff";
    case NLOPT_FORCED_STOP: return "stopped";
    default: break;  // NLopt's count sentinels
  }
  return "NLopt result " + std::to_string(static_cast<int>(r));
}

// State the NLopt callback works on: parameters are scaled to u in [0, 1] so one tolerance and
// one step fraction suit parameters in millimetres and degrees alike.
struct Run {
  const Objective* objective;
  const OptimizerSettings* settings;
  EvaluationCache* cache;
  const std::function<void(const Evaluation&)>* on_evaluation;
  std::vector<double> lower, upper;
  std::string phase;
  OptimizerResult result;
  std::chrono::steady_clock::time_point start;
  nlopt_opt opt = nullptr;       ///< the phase's optimiser (to stop it at the budget)
  int budget_end = 0;            ///< result.evaluations at which the phase's budget is spent
  bool out_of_budget = false;

  std::vector<double> physical(const double* u) const {
    std::vector<double> x(lower.size());
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = lower[i] + std::clamp(u[i], 0.0, 1.0) * (upper[i] - lower[i]);
    return x;
  }

  // The objective at x, its failures caught and penalised (thread-safe: the objective is).
  Evaluation compute(const std::vector<double>& x) const {
    Evaluation e;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      e = (*objective)(x);
      e.x = x;
      if (!std::isfinite(e.cost)) {
        e.ok = false;
        e.error = "cost is not finite (" + number_text(e.cost) + ")";
      }
    } catch (const std::exception& ex) {
      e = Evaluation{};
      e.x = x;
      e.ok = false;
      e.error = ex.what();
    }
    if (!e.ok) e.cost = settings->failure_penalty;
    e.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return e;
  }

  // The cached evaluation of x, if there is one the caller can use.
  const Evaluation* reusable(const std::vector<double>& x, bool need_residuals) const {
    const Evaluation* hit = cache->find(x);
    return hit && need_residuals && hit->ok && hit->residuals.empty() ? nullptr : hit;
  }

  // An evaluation counted, in the order the optimiser asked for it: from the cache when x was
  // evaluated before, else `fresh` (computed now or ahead). With `need_residuals`, a cached
  // evaluation without residuals (replayed from a history file) is computed again.
  Evaluation record(const std::vector<double>& x, const Evaluation* fresh, bool need_residuals = false) {
    Evaluation e;
    if (const Evaluation* hit = reusable(x, need_residuals)) {
      e = *hit;
      e.cached = true;
      ++result.cached;
    } else {
      e = fresh ? *fresh : compute(x);
      cache->insert(e);
    }
    e.phase = phase;
    ++result.evaluations;
    if (!e.ok) ++result.failed;
    if (result.x.empty() || e.cost < result.cost) {
      result.x = x;
      result.cost = e.cost;
    }
    if (*on_evaluation) (*on_evaluation)(e);
    return e;
  }

  // Evaluations of `points` (not yet cached ones computed together on `settings->jobs`
  // threads), then counted in order, as a one-at-a-time run would: the history and the result
  // do not depend on the thread count.
  std::vector<Evaluation> record_all(const std::vector<std::vector<double>>& points, bool need_residuals = false) {
    std::vector<std::size_t> uncached;
    for (std::size_t p = 0; p < points.size(); ++p)
      if (!reusable(points[p], need_residuals)) uncached.push_back(p);
    std::vector<std::optional<Evaluation>> ahead(points.size());
    parallel_tasks(uncached.size(), [&](std::size_t t) { ahead[uncached[t]] = compute(points[uncached[t]]); },
                   settings->jobs > 0 ? static_cast<unsigned>(settings->jobs) : 0U);
    std::vector<Evaluation> out;
    for (std::size_t p = 0; p < points.size(); ++p) out.push_back(record(points[p], ahead[p] ? &*ahead[p] : nullptr, need_residuals));
    return out;
  }

  double evaluate(const double* u) { return record(physical(u), nullptr).cost; }

  // Central differences of the cost in u (one-sided against a bound), two evaluations per
  // parameter (together, record_all); the phase stops (NLopt forced stop) when they would
  // overrun its budget.
  void gradient(const double* u, unsigned n, double* grad) {
    const std::string value_phase = phase;
    phase += " gradient";
    const unsigned affordable = static_cast<unsigned>(std::clamp((budget_end - result.evaluations) / 2, 0, static_cast<int>(n)));
    std::vector<std::vector<double>> points;
    std::vector<double> lo(n), hi(n);
    for (unsigned i = 0; i < affordable; ++i) {
      const double h = settings->gradient_step;
      hi[i] = std::min(1.0, u[i] + h);
      lo[i] = std::max(0.0, u[i] - h);
      for (const double v : {hi[i], lo[i]}) {
        std::vector<double> at(u, u + n);
        at[i] = v;
        points.push_back(physical(at.data()));
      }
    }
    // Every point differs from u in one coordinate, so two of them coincide only where both
    // are u, which the value evaluation just before has put in the cache.
    const std::vector<Evaluation> e = record_all(points);
    for (unsigned i = 0; i < affordable; ++i) grad[i] = (e[2 * i].cost - e[2 * i + 1].cost) / (hi[i] - lo[i]);
    if (affordable < n) {
      std::fill(grad + affordable, grad + n, 0.0);
      out_of_budget = true;
      nlopt_force_stop(opt);
    }
    phase = value_phase;
  }
};

double callback(unsigned n, const double* u, double* grad, void* data) {
  Run& run = *static_cast<Run*>(data);
  const double f = run.evaluate(u);
  if (grad) run.gradient(u, n, grad);
  return f;
}

nlopt_result run_phase(Run& run, const AlgorithmName& algorithm, std::vector<double>& u, int max_evaluations, double max_time_s) {
  const unsigned k = static_cast<unsigned>(u.size());
  nlopt_opt opt = nlopt_create(algorithm.id, k);
  if (!opt) throw ProcessError("NLopt could not create the " + std::string(algorithm.name) + " optimiser");
  const std::vector<double> zeros(k, 0.0), ones(k, 1.0), step(k, run.settings->initial_step);
  nlopt_set_lower_bounds(opt, zeros.data());
  nlopt_set_upper_bounds(opt, ones.data());
  nlopt_set_min_objective(opt, callback, &run);
  nlopt_set_maxeval(opt, max_evaluations);
  if (max_time_s > 0) nlopt_set_maxtime(opt, max_time_s);
  nlopt_set_xtol_abs1(opt, run.settings->x_tolerance);
  if (run.settings->f_tolerance > 0) nlopt_set_ftol_abs(opt, run.settings->f_tolerance);
  if (!algorithm.global) nlopt_set_initial_step(opt, step.data());
  if (algorithm.id == NLOPT_GN_ISRES || algorithm.id == NLOPT_GN_CRS2_LM) nlopt_set_population(opt, 0);
  run.phase = algorithm.name;
  run.opt = opt;
  run.budget_end = run.result.evaluations + max_evaluations;
  double f = 0;
  const nlopt_result r = nlopt_optimize(opt, u.data(), &f);
  nlopt_destroy(opt);
  run.opt = nullptr;
  if (r == NLOPT_FORCED_STOP && run.out_of_budget) return NLOPT_MAXEVAL_REACHED;
  return r;
}

double sum_of_squares(const Evaluation& e) {
  double s = 0;
  for (double r : e.residuals) s += r * r;
  return s;
}

// Levenberg-Marquardt in the scaled parameters u in [0, 1]^k: a forward-difference Jacobian
// (backward at the upper bound, or where the forward point failed) at each accepted point, its k
// points evaluated together; then
// steps solving (JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr, projected onto the box, λ shrunk after a step that
// lowers the sum of squares and grown after one that does not (or fails). Stops when a step
// changes every parameter by less than x_tolerance (straight after a Jacobian: converged; after
// rejected steps: no step that long lowers the sum), when the root sum of squares drops by less
// than f_tolerance, or at the budget. Returns the stop reason; u is left
// at the last accepted point, `accepted` its evaluation.
std::string run_least_squares(Run& run, std::vector<double>& u, int max_evaluations, double max_time_s, Evaluation& accepted) {
  const OptimizerSettings& settings = *run.settings;
  run.phase = kLeastSquares;
  const int end = run.result.evaluations + max_evaluations;
  const std::size_t k = u.size();
  auto out_of_time = [&] {
    return max_time_s > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - run.start).count() >= max_time_s;
  };
  accepted = run.record(run.physical(u.data()), nullptr, true);
  if (!accepted.ok) throw ProcessError(std::string(kLeastSquares) + ": the start point failed: " + accepted.error);
  if (accepted.residuals.empty()) throw InputError(std::string(kLeastSquares) + " needs an objective that gives residuals (this one gives none)");
  const Eigen::Index m = static_cast<Eigen::Index>(accepted.residuals.size());
  auto usable = [&](const Evaluation& e) { return e.ok && static_cast<Eigen::Index>(e.residuals.size()) == m; };
  auto vec = [&](const Evaluation& e) { return Eigen::Map<const Eigen::VectorXd>(e.residuals.data(), m); };
  double S = sum_of_squares(accepted);
  double lambda = 1e-3;
  Eigen::MatrixXd J(m, static_cast<Eigen::Index>(k));
  while (true) {
    if (out_of_time()) return "max_time_s reached";
    if (run.result.evaluations + static_cast<int>(k) + 1 > end) return "max_evaluations reached";
    const std::string value_phase = run.phase;
    run.phase += " jacobian";
    // u with parameter i moved by h[i], in the objective's units.
    std::vector<double> h(k);
    auto moved = [&](std::size_t i) {
      std::vector<double> at = u;
      at[i] += h[i];
      return run.physical(at.data());
    };
    std::vector<std::vector<double>> points;
    for (std::size_t i = 0; i < k; ++i) {
      h[i] = u[i] + settings.gradient_step <= 1.0 ? settings.gradient_step : -settings.gradient_step;
      points.push_back(moved(i));
    }
    std::vector<Evaluation> column = run.record_all(points, true);
    // A failed difference point is taken again on the other side; where that fails too (or the
    // budget has no room for it), the parameter is left out of this iteration's steps.
    std::vector<std::size_t> retry;
    std::vector<std::vector<double>> other;
    for (std::size_t i = 0; i < k; ++i)
      if (!usable(column[i]) && u[i] - h[i] >= 0.0 && u[i] - h[i] <= 1.0 && run.result.evaluations + static_cast<int>(retry.size()) + 1 < end) {
        retry.push_back(i);
        h[i] = -h[i];
        other.push_back(moved(i));
      }
    const std::vector<Evaluation> again = run.record_all(other, true);
    for (std::size_t r = 0; r < retry.size(); ++r) column[retry[r]] = again[r];
    run.phase = value_phase;
    for (std::size_t i = 0; i < k; ++i) {
      const Eigen::Index c = static_cast<Eigen::Index>(i);
      J.col(c) = usable(column[i]) ? Eigen::VectorXd((vec(column[i]) - vec(accepted)) / h[i]) : Eigen::VectorXd::Zero(m);
    }
    // Fewer residuals than parameters leave the rest of the k singular values at zero.
    run.result.jacobian_singular_values.assign(k, 0.0);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
    for (Eigen::Index i = 0; i < svd.singularValues().size(); ++i) run.result.jacobian_singular_values[static_cast<std::size_t>(i)] = svd.singularValues()[i];
    const Eigen::VectorXd weakest = svd.matrixV().col(svd.matrixV().cols() - 1);
    run.result.weakest_direction.assign(weakest.data(), weakest.data() + weakest.size());

    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * vec(accepted);
    const double floor = 1e-12 * std::max(1e-300, JtJ.diagonal().maxCoeff());
    bool stepped = false;
    int rejected = 0;
    while (!stepped) {
      if (out_of_time()) return "max_time_s reached";
      if (run.result.evaluations >= end) return "max_evaluations reached";
      if (lambda > 1e10) return "no step lowers the residuals";
      Eigen::MatrixXd A = JtJ;
      for (Eigen::Index i = 0; i < A.rows(); ++i) A(i, i) += lambda * std::max(JtJ(i, i), floor);
      const Eigen::VectorXd delta = A.ldlt().solve(-g);
      std::vector<double> next(k);
      double largest = 0;
      for (std::size_t i = 0; i < k; ++i) {
        next[i] = std::clamp(u[i] + delta[static_cast<Eigen::Index>(i)], 0.0, 1.0);
        largest = std::max(largest, std::abs(next[i] - u[i]));
      }
      if (!(largest >= settings.x_tolerance))
        return rejected == 0 ? "step below x_tolerance" : "no step above x_tolerance lowers the residuals";
      const Evaluation e = run.record(run.physical(next.data()), nullptr, true);
      if (usable(e) && sum_of_squares(e) < S) {
        const double drop = std::sqrt(S) - std::sqrt(sum_of_squares(e));
        u = next;
        accepted = e;
        S = sum_of_squares(e);
        lambda = std::max(lambda / 3, 1e-12);
        stepped = true;
        if (settings.f_tolerance > 0 && drop < settings.f_tolerance) return "cost change below f_tolerance";
      } else {
        lambda *= 4;
        ++rejected;
      }
    }
  }
}

}  // namespace

std::vector<std::string> algorithm_names() {
  std::vector<std::string> out;
  for (const AlgorithmName& a : kAlgorithms) out.push_back(a.name);
  out.push_back(kLeastSquares);
  return out;
}

void check_algorithm(const std::string& name, bool allow_none) {
  if (find_algorithm(name) || name == kLeastSquares || (allow_none && name == "none")) return;
  std::string list;
  for (const AlgorithmName& a : kAlgorithms) list += std::string(list.empty() ? "" : ", ") + a.name;
  list += std::string(", ") + kLeastSquares;
  throw InputError("unknown optimisation algorithm '" + name + "' (choose " + list + (allow_none ? ", or none" : "") + ")");
}

bool is_global(const std::string& algorithm) {
  const AlgorithmName* a = find_algorithm(algorithm);
  return a && a->global;
}

std::string EvaluationCache::key(const std::vector<double>& x) {
  std::string k;
  for (double v : x) {
    append_number(k, v);
    k += ',';
  }
  return k;
}

const Evaluation* EvaluationCache::find(const std::vector<double>& x) const {
  const auto it = by_key_.find(key(x));
  return it == by_key_.end() ? nullptr : &it->second;
}

void EvaluationCache::insert(const Evaluation& e) { by_key_[key(e.x)] = e; }

OptimizerResult minimize(const Objective& objective, const std::vector<double>& x0, const std::vector<double>& lower,
                         const std::vector<double>& upper, const OptimizerSettings& settings, EvaluationCache& cache,
                         const std::function<void(const Evaluation&)>& on_evaluation) {
  const std::size_t k = x0.size();
  if (k == 0) throw InputError("optimiser: no parameters to optimise");
  if (lower.size() != k || upper.size() != k) throw InputError("optimiser: bounds do not match the parameters");
  for (std::size_t i = 0; i < k; ++i)
    if (!(std::isfinite(lower[i]) && std::isfinite(upper[i]) && lower[i] < upper[i]) || !std::isfinite(x0[i]))
      throw InputError("optimiser: parameter " + std::to_string(i) + ": bounds [" + number_text(lower[i]) + ", " + number_text(upper[i]) +
                       "] and start " + number_text(x0[i]) + " must be finite with lower < upper");
  check_algorithm(settings.algorithm);
  check_algorithm(settings.polish, true);
  if (settings.max_evaluations < 1) throw InputError("optimiser: max_evaluations " + std::to_string(settings.max_evaluations) + " must be at least 1");
  if (!(settings.initial_step > 0 && settings.initial_step <= 1)) throw InputError("optimiser: initial_step must be in (0, 1]");
  if (!(settings.gradient_step > 0 && settings.gradient_step <= 0.5)) throw InputError("optimiser: gradient_step must be in (0, 0.5]");
  if (!(settings.global_fraction > 0 && settings.global_fraction <= 1)) throw InputError("optimiser: global_fraction must be in (0, 1]");
  if (!(settings.x_tolerance >= 0) || !(settings.f_tolerance >= 0) || !(settings.max_time_s >= 0))
    throw InputError("optimiser: tolerances and max_time_s must be >= 0");
  if (is_global(settings.polish)) throw InputError("optimiser: polish '" + settings.polish + "' must be a local method");

  Run run{&objective, &settings, &cache, &on_evaluation, lower, upper, "", {}, std::chrono::steady_clock::now(), nullptr, 0, false};
  nlopt_srand(settings.seed);
  std::vector<double> u(k);
  for (std::size_t i = 0; i < k; ++i) u[i] = std::clamp((x0[i] - lower[i]) / (upper[i] - lower[i]), 0.0, 1.0);

  auto remaining_time = [&] {
    if (settings.max_time_s <= 0) return 0.0;
    const double used = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.start).count();
    return std::max(1e-3, settings.max_time_s - used);
  };
  // A local phase from u with `budget` evaluations: the stop reason.
  auto local = [&](const std::string& name, int budget) -> std::string {
    if (name == kLeastSquares) {
      Evaluation accepted;
      const std::string why = run_least_squares(run, u, budget, settings.max_time_s, accepted);
      run.result.x = accepted.x;
      run.result.cost = accepted.cost;
      return why;
    }
    const nlopt_result r = run_phase(run, *find_algorithm(name), u, budget, remaining_time());
    if (r < 0 && r != NLOPT_ROUNDOFF_LIMITED && r != NLOPT_FORCED_STOP) throw ProcessError("optimiser " + name + ": " + result_text(r));
    return result_text(r);
  };
  const AlgorithmName* main = find_algorithm(settings.algorithm);
  if (main && main->global) {
    const int budget = std::max(1, static_cast<int>(settings.global_fraction * settings.max_evaluations));
    const nlopt_result r = run_phase(run, *main, u, budget, remaining_time());
    const int left = settings.max_evaluations - run.result.evaluations;
    const bool out_of_time = r == NLOPT_MAXTIME_REACHED;
    if (settings.polish != "none" && left > 0 && !out_of_time && !run.result.x.empty()) {
      for (std::size_t i = 0; i < k; ++i) u[i] = (run.result.x[i] - lower[i]) / (upper[i] - lower[i]);
      run.result.stop_reason = local(settings.polish, left);
    } else {
      if (r < 0 && r != NLOPT_ROUNDOFF_LIMITED && r != NLOPT_FORCED_STOP) throw ProcessError("optimiser " + settings.algorithm + ": " + result_text(r));
      run.result.stop_reason = result_text(r);
    }
  } else {
    run.result.stop_reason = local(settings.algorithm, settings.max_evaluations);
  }
  run.result.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.start).count();
  return run.result;
}

}  // namespace arthro::optimize
