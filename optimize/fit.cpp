#include "optimize/fit.h"

#include <cmath>
#include <exception>

#include "common/error.h"
#include "optimize/optimizer.h"

namespace arthro::optimize {

FitResult fit_family(const mesh::implant::Family& family, const std::vector<Eigen::Vector3d>& points_B,
                     const mesh::implant::Placement& placement, const std::vector<double>& start, const FitSettings& settings) {
  const std::vector<mesh::implant::Parameter> params = family.parameters();
  if (start.size() != params.size()) throw InputError("fit: " + std::to_string(start.size()) + " start values for " + std::to_string(params.size()) + " parameters");
  family.check(start);
  std::vector<int> free;
  if (settings.free.empty()) {
    for (std::size_t i = 0; i < params.size(); ++i) free.push_back(static_cast<int>(i));
  } else {
    for (const std::string& name : settings.free) {
      const int i = mesh::implant::parameter_index(family, name);
      if (i < 0) throw InputError("fit: '" + name + "' is not a parameter of " + family.name());
      free.push_back(i);
    }
  }
  if (points_B.size() < free.size() * 3) throw InputError("fit: " + std::to_string(points_B.size()) + " points are too few for " + std::to_string(free.size()) + " parameters");

  std::vector<Eigen::Vector3d> points_I;
  for (const Eigen::Vector3d& p : points_B) points_I.push_back(placement.to_family(p));
  std::vector<char> keep(points_I.size(), 1);

  FitResult result;
  result.points_given = static_cast<int>(points_I.size());
  result.values = start;
  std::vector<double> lower, upper, x0;
  for (int i : free) {
    lower.push_back(params[static_cast<std::size_t>(i)].lower);
    upper.push_back(params[static_cast<std::size_t>(i)].upper);
  }
  auto full_values = [&](const std::vector<double>& x) {
    std::vector<double> v = result.values;
    for (std::size_t j = 0; j < free.size(); ++j) v[static_cast<std::size_t>(free[j])] = x[j];
    return v;
  };
  auto mean_square = [&](const std::vector<double>& v) {
    double sum = 0;
    int n = 0;
    for (std::size_t p = 0; p < points_I.size(); ++p)
      if (keep[p]) {
        const double d = family.articular_distance(v, points_I[p]);
        sum += d * d;
        ++n;
      }
    return n ? sum / n : 0.0;
  };
  // Mean square in mm^2: of order one, as NLopt's tolerances expect. Infeasible parameter sets
  // (the family's check) cost more than any fit.
  const double infeasible = 1e6;
  OptimizerSettings os;
  os.algorithm = "bobyqa";
  os.max_evaluations = settings.max_evaluations;
  os.x_tolerance = 1e-7;
  os.failure_penalty = infeasible;
  for (int round = 0; round < std::max(1, settings.rounds); ++round) {
    x0.clear();
    for (int i : free) x0.push_back(result.values[static_cast<std::size_t>(i)]);
    Objective objective = [&](const std::vector<double>& x) {
      const std::vector<double> v = full_values(x);
      family.check(v);  // throws: a failed (penalised) evaluation
      Evaluation e;
      e.cost = mean_square(v) * 1e6;
      return e;
    };
    EvaluationCache cache;
    const OptimizerResult r = minimize(objective, x0, lower, upper, os, cache);
    result.evaluations += r.evaluations;
    if (r.cost >= infeasible) throw ProcessError("fit: no parameter set of " + family.name() + " near the start makes a valid implant");
    result.values = full_values(r.x);
    const double rms = std::sqrt(mean_square(result.values));
    if (round + 1 == std::max(1, settings.rounds)) break;
    const double limit = std::max(settings.trim_floor_m, settings.trim_factor * rms);
    int kept = 0;
    for (std::size_t p = 0; p < points_I.size(); ++p) {
      keep[p] = family.articular_distance(result.values, points_I[p]) <= limit;
      kept += keep[p];
    }
    if (kept < static_cast<int>(free.size()) * 3) throw ProcessError("fit: fewer than " + std::to_string(free.size() * 3) + " points lie near the fitted surface");
  }
  result.rms_m = 0;
  for (std::size_t p = 0; p < points_I.size(); ++p)
    if (keep[p]) {
      const double d = family.articular_distance(result.values, points_I[p]);
      result.rms_m += d * d;
      result.max_m = std::max(result.max_m, d);
      ++result.points_used;
    }
  result.rms_m = std::sqrt(result.rms_m / std::max(1, result.points_used));
  return result;
}

}  // namespace arthro::optimize
