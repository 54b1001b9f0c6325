#include "optimize/optimizer.h"

#include <nlopt.h>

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

  // An evaluation counted, in the order the optimiser asked for it: from the cache when x was
  // evaluated before, else `fresh` (computed now or ahead).
  double record(const std::vector<double>& x, const Evaluation* fresh) {
    Evaluation e;
    if (const Evaluation* hit = cache->find(x)) {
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
    return e.cost;
  }

  double evaluate(const double* u) { return record(physical(u), nullptr); }

  // Central differences of the cost in u (one-sided against a bound), two evaluations per
  // parameter; the phase stops (NLopt forced stop) when they would overrun its budget. The
  // points are independent, so those not yet evaluated run together on `settings->jobs`
  // threads; they are then counted in the order of a one-at-a-time run, so the history and
  // the result do not depend on the thread count.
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
    std::vector<std::size_t> todo;
    for (std::size_t p = 0; p < points.size(); ++p)
      if (!cache->find(points[p])) todo.push_back(p);
    std::vector<std::optional<Evaluation>> ahead(points.size());
    parallel_tasks(todo.size(), [&](std::size_t t) { ahead[todo[t]] = compute(points[todo[t]]); }, settings->jobs > 0 ? static_cast<unsigned>(settings->jobs) : 0U);
    auto fresh = [&](std::size_t p) { return ahead[p] ? &*ahead[p] : nullptr; };
    for (unsigned i = 0; i < affordable; ++i) {
      const double f_hi = record(points[2 * i], fresh(2 * i));
      const double f_lo = record(points[2 * i + 1], fresh(2 * i + 1));
      grad[i] = (f_hi - f_lo) / (hi[i] - lo[i]);
    }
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

}  // namespace

std::vector<std::string> algorithm_names() {
  std::vector<std::string> out;
  for (const AlgorithmName& a : kAlgorithms) out.push_back(a.name);
  return out;
}

void check_algorithm(const std::string& name, bool allow_none) {
  if (find_algorithm(name) || (allow_none && name == "none")) return;
  std::string list;
  for (const AlgorithmName& a : kAlgorithms) list += std::string(list.empty() ? "" : ", ") + a.name;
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

  const AlgorithmName& main = *find_algorithm(settings.algorithm);
  auto remaining_time = [&] {
    if (settings.max_time_s <= 0) return 0.0;
    const double used = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.start).count();
    return std::max(1e-3, settings.max_time_s - used);
  };
  nlopt_result r;
  if (main.global) {
    const int budget = std::max(1, static_cast<int>(settings.global_fraction * settings.max_evaluations));
    r = run_phase(run, main, u, budget, remaining_time());
    const int left = settings.max_evaluations - run.result.evaluations;
    const bool out_of_time = r == NLOPT_MAXTIME_REACHED;
    if (settings.polish != "none" && left > 0 && !out_of_time && !run.result.x.empty()) {
      for (std::size_t i = 0; i < k; ++i) u[i] = (run.result.x[i] - lower[i]) / (upper[i] - lower[i]);
      r = run_phase(run, *find_algorithm(settings.polish), u, left, remaining_time());
    }
  } else {
    r = run_phase(run, main, u, settings.max_evaluations, remaining_time());
  }
  if (r < 0 && r != NLOPT_ROUNDOFF_LIMITED && r != NLOPT_FORCED_STOP)
    throw ProcessError("optimiser " + settings.algorithm + ": " + result_text(r));
  run.result.stop_reason = result_text(r);
  run.result.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.start).count();
  return run.result;
}

}  // namespace arthro::optimize
