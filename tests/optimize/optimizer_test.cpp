#include "optimize/optimizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "common/error.h"

namespace arthro::optimize {
namespace {

Evaluation quadratic(const std::vector<double>& x) {
  Evaluation e;
  e.cost = (x[0] - 0.3) * (x[0] - 0.3) + 10 * (x[1] + 1.2) * (x[1] + 1.2);
  e.residuals = {x[0] - 0.3, std::sqrt(10.0) * (x[1] + 1.2)};
  e.terms["a"] = x[0];
  return e;
}

class Algorithms : public ::testing::TestWithParam<std::string> {};

TEST_P(Algorithms, find_the_minimum_of_a_bounded_quadratic) {
  OptimizerSettings s;
  s.algorithm = GetParam();
  s.max_evaluations = 3000;
  s.x_tolerance = 1e-7;
  EvaluationCache cache;
  const OptimizerResult r = minimize(quadratic, {1.0, 1.0}, {-2, -2}, {2, 2}, s, cache);
  EXPECT_NEAR(r.x[0], 0.3, 0.02) << r.stop_reason;
  EXPECT_NEAR(r.x[1], -1.2, 0.02) << r.stop_reason;
  EXPECT_LE(r.evaluations, 3000);
}

INSTANTIATE_TEST_SUITE_P(Optimizer, Algorithms, ::testing::Values("bobyqa", "cobyla", "neldermead", "sbplx", "slsqp", "mma", "lbfgs", "direct_l", "crs2", "isres",
                                                               "levenberg_marquardt"));

TEST(Optimizer, minimum_on_a_bound_is_found_there) {
  OptimizerSettings s;
  EvaluationCache cache;
  const OptimizerResult r = minimize(quadratic, {0.0, 0.0}, {0.5, -1}, {2, 2}, s, cache);
  EXPECT_NEAR(r.x[0], 0.5, 1e-6);
  EXPECT_NEAR(r.x[1], -1, 1e-6);
}

TEST(Optimizer, failed_evaluations_are_penalised_and_logged_not_fatal) {
  OptimizerSettings s;
  s.failure_penalty = 50;
  s.max_evaluations = 200;
  int failures = 0;
  auto objective = [](const std::vector<double>& x) {
    if (x[0] > 1.0) throw ProcessError("simulation diverged");
    return quadratic(x);
  };
  EvaluationCache cache;
  const OptimizerResult r = minimize(objective, {0.9, 0.0}, {-2, -2}, {2, 2}, s, cache, [&](const Evaluation& e) {
    if (!e.ok) {
      ++failures;
      EXPECT_EQ(e.cost, 50);
      EXPECT_EQ(e.error, "simulation diverged");
    }
  });
  EXPECT_GT(failures, 0);
  EXPECT_EQ(r.failed, failures);
  EXPECT_NEAR(r.x[0], 0.3, 0.02);
}

TEST(Optimizer, a_restart_replays_cached_evaluations_and_ends_at_the_same_point) {
  OptimizerSettings s;
  s.max_evaluations = 60;
  s.x_tolerance = 0;  // run to the budget
  int calls = 0;
  auto counted = [&](const std::vector<double>& x) {
    ++calls;
    return quadratic(x);
  };
  EvaluationCache first;
  const OptimizerResult a = minimize(counted, {1.0, 1.0}, {-2, -2}, {2, 2}, s, first);
  const int calls_first = calls;
  ASSERT_EQ(a.evaluations, 60);
  // Interrupted after 25 evaluations: only those are in the cache of the second run.
  EvaluationCache partial;
  int seen = 0;
  calls = 0;
  s.max_evaluations = 25;
  minimize(counted, {1.0, 1.0}, {-2, -2}, {2, 2}, s, partial, [&](const Evaluation&) { ++seen; });
  s.max_evaluations = 60;
  calls = 0;
  const OptimizerResult b = minimize(counted, {1.0, 1.0}, {-2, -2}, {2, 2}, s, partial);
  EXPECT_EQ(b.x, a.x);
  EXPECT_EQ(b.cost, a.cost);
  EXPECT_GE(b.cached, 25);               // the replay (and any point the method revisits)
  EXPECT_LE(calls, calls_first - 25);    // only the points after the interruption are evaluated
}

TEST(Optimizer, stops_at_the_evaluation_budget) {
  OptimizerSettings s;
  s.max_evaluations = 7;
  s.x_tolerance = 0;
  EvaluationCache cache;
  const OptimizerResult r = minimize(quadratic, {1.0, 1.0}, {-2, -2}, {2, 2}, s, cache);
  EXPECT_EQ(r.evaluations, 7);
  EXPECT_EQ(r.stop_reason, "max_evaluations reached");
}

TEST(Optimizer, gradient_methods_use_central_differences_within_the_budget) {
  // On a smooth cost a gradient method needs far fewer evaluations than the tolerance would
  // suggest, logs its difference evaluations as such, and never overruns the budget.
  for (const char* algorithm : {"slsqp", "lbfgs"}) {
    OptimizerSettings s;
    s.algorithm = algorithm;
    s.max_evaluations = 60;
    s.x_tolerance = 1e-9;
    EvaluationCache cache;
    int value = 0, gradient = 0;
    const OptimizerResult r = minimize(quadratic, {1.0, 1.0}, {-2, -2}, {2, 2}, s, cache, [&](const Evaluation& e) {
      (e.phase == std::string(algorithm) + " gradient" ? gradient : value) += 1;
    });
    EXPECT_NEAR(r.x[0], 0.3, 1e-4) << algorithm << ": " << r.stop_reason;
    EXPECT_NEAR(r.x[1], -1.2, 1e-4) << algorithm;
    // Two per parameter for each gradient asked for (line searches ask for values alone).
    EXPECT_GT(gradient, 0) << algorithm;
    EXPECT_EQ(gradient % 4, 0) << algorithm;
    EXPECT_LE(gradient, 4 * value) << algorithm;
    EXPECT_LE(r.evaluations, 60) << algorithm;
  }
  OptimizerSettings s;
  s.algorithm = "slsqp";
  s.max_evaluations = 8;  // one value and its gradient (5), then a value whose gradient does not fit
  s.x_tolerance = 0;
  EvaluationCache cache;
  const OptimizerResult r = minimize(quadratic, {1.0, 1.0}, {-2, -2}, {2, 2}, s, cache);
  EXPECT_LE(r.evaluations, 8);
  EXPECT_EQ(r.stop_reason, "max_evaluations reached");
  s.gradient_step = 0;
  EXPECT_THROW(minimize(quadratic, {0, 0}, {-2, -2}, {2, 2}, s, cache), InputError);
}

// A gradient's evaluations run together on several threads: the history (points, costs, phases,
// cache hits, failures) and the result are those of a one-at-a-time run.
TEST(Optimizer, parallel_gradients_give_the_history_of_a_sequential_run) {
  auto sometimes_failing = [](const std::vector<double>& x) {  // Rosenbrock's valley, with a hole
    if (x[0] > -1.0 && x[0] < -0.5 && x[1] > 0.8) throw ProcessError("no implant here");
    Evaluation e;
    e.cost = (1 - x[0]) * (1 - x[0]) + 100 * (x[1] - x[0] * x[0]) * (x[1] - x[0] * x[0]);
    return e;
  };
  struct Row {
    std::vector<double> x;
    double cost;
    std::string phase;
    bool ok, cached;
    bool operator==(const Row& o) const { return x == o.x && cost == o.cost && phase == o.phase && ok == o.ok && cached == o.cached; }
  };
  for (const char* algorithm : {"slsqp", "lbfgs", "mma"}) {
    std::vector<Row> rows[2];
    OptimizerResult results[2];
    for (const int jobs : {1, 4}) {
      OptimizerSettings s;
      s.algorithm = algorithm;
      s.x_tolerance = 0;
      s.jobs = jobs;
      // A run stopped early, then resumed: the resumed run replays the first part from the
      // cache, gradients included, then evaluates on.
      EvaluationCache cache;
      s.max_evaluations = 20;
      minimize(sometimes_failing, {-1.5, 1.8}, {-2, -2}, {2, 2}, s, cache);
      s.max_evaluations = 45;
      std::vector<Row>& out = rows[jobs == 1 ? 0 : 1];
      results[jobs == 1 ? 0 : 1] = minimize(sometimes_failing, {-1.5, 1.8}, {-2, -2}, {2, 2}, s, cache,
                                            [&](const Evaluation& e) { out.push_back({e.x, e.cost, e.phase, e.ok, e.cached}); });
    }
    ASSERT_GT(rows[0].size(), 25u) << algorithm;
    int replayed = 0;
    for (const Row& r : rows[0]) replayed += r.cached;
    EXPECT_GE(replayed, 15) << algorithm;                // the first run's, from the cache
    EXPECT_FALSE(rows[0].back().cached) << algorithm;    // then evaluated on
    EXPECT_TRUE(rows[0] == rows[1]) << algorithm;
    EXPECT_EQ(results[0].x, results[1].x) << algorithm;
    EXPECT_EQ(results[0].evaluations, results[1].evaluations) << algorithm;
    EXPECT_EQ(results[0].failed, results[1].failed) << algorithm;
  }
}

// Rosenbrock's valley as residuals (10 (y - x²), 1 - x): zero at (1, 1).
Evaluation rosenbrock(const std::vector<double>& x) {
  Evaluation e;
  e.residuals = {10 * (x[1] - x[0] * x[0]), 1 - x[0]};
  e.cost = e.residuals[0] * e.residuals[0] + e.residuals[1] * e.residuals[1];
  return e;
}

TEST(Optimizer, levenberg_marquardt_solves_a_zero_residual_problem_in_few_evaluations) {
  std::vector<std::string> rows[2];
  OptimizerResult results[2];
  for (const int jobs : {1, 3}) {
    OptimizerSettings s;
    s.algorithm = "levenberg_marquardt";
    s.x_tolerance = 1e-10;
    s.gradient_step = 1e-7;
    s.max_evaluations = 200;
    s.jobs = jobs;
    EvaluationCache cache;
    int jacobian = 0;
    std::vector<std::string>& out = rows[jobs == 1 ? 0 : 1];
    const OptimizerResult r = minimize(rosenbrock, {-1.5, 1.8}, {-2, -2}, {2, 2}, s, cache, [&](const Evaluation& e) {
      jacobian += e.phase == "levenberg_marquardt jacobian";
      out.push_back(EvaluationCache::key(e.x) + e.phase);
    });
    EXPECT_NEAR(r.x[0], 1.0, 1e-6) << r.stop_reason;
    EXPECT_NEAR(r.x[1], 1.0, 1e-6) << r.stop_reason;
    EXPECT_LT(r.evaluations, 120) << r.stop_reason;
    EXPECT_EQ(jacobian % 2, 0);
    EXPECT_GT(jacobian, 0);
    // The Jacobian at (1, 1) per full range (4): [[-80, 40], [-4, 0]]·... two clear singular values.
    ASSERT_EQ(r.jacobian_singular_values.size(), 2u);
    EXPECT_GT(r.jacobian_singular_values[1], 1.0);
    results[jobs == 1 ? 0 : 1] = r;
  }
  EXPECT_EQ(rows[0], rows[1]);  // the Jacobian's points run together, logged in order
  EXPECT_EQ(results[0].x, results[1].x);
}

TEST(Optimizer, levenberg_marquardt_names_the_combination_the_residuals_cannot_see) {
  // Only x + y is measured: the singular value of x - y is zero and its direction is reported.
  auto sum_only = [](const std::vector<double>& x) {
    Evaluation e;
    e.residuals = {x[0] + x[1] - 1};
    e.cost = std::abs(e.residuals[0]);
    return e;
  };
  OptimizerSettings s;
  s.algorithm = "levenberg_marquardt";
  s.max_evaluations = 50;
  s.x_tolerance = 1e-9;
  EvaluationCache cache;
  const OptimizerResult r = minimize(sum_only, {1.5, 1.5}, {-2, -2}, {2, 2}, s, cache);
  EXPECT_NEAR(r.x[0] + r.x[1], 1.0, 1e-6) << r.stop_reason;
  ASSERT_EQ(r.jacobian_singular_values.size(), 2u);
  EXPECT_NEAR(r.jacobian_singular_values[0], 4 * std::sqrt(2.0), 1e-5);  // per full range of 4
  EXPECT_NEAR(r.jacobian_singular_values[1], 0.0, 1e-9);
  ASSERT_EQ(r.weakest_direction.size(), 2u);
  EXPECT_NEAR(std::abs(r.weakest_direction[0] - r.weakest_direction[1]), std::sqrt(2.0), 1e-6);
}

TEST(Optimizer, levenberg_marquardt_takes_a_failed_difference_on_the_other_side) {
  // Nothing beyond x = 0.3 can be evaluated, and the minimum lies on that edge: the forward
  // differences there fail and are taken backwards, so the Jacobian keeps both columns.
  auto edge = [](const std::vector<double>& x) {
    if (x[0] > 0.3) throw ProcessError("no implant here");
    return quadratic(x);
  };
  OptimizerSettings s;
  s.algorithm = "levenberg_marquardt";
  s.max_evaluations = 80;
  EvaluationCache cache;
  const OptimizerResult r = minimize(edge, {-1.0, 1.0}, {-2, -2}, {2, 2}, s, cache);
  EXPECT_NEAR(r.x[0], 0.3, 1e-3) << r.stop_reason;
  EXPECT_NEAR(r.x[1], -1.2, 1e-3) << r.stop_reason;
  EXPECT_GT(r.failed, 0);
  ASSERT_EQ(r.jacobian_singular_values.size(), 2u);
  EXPECT_GT(r.jacobian_singular_values[1], 1.0);
}

TEST(Optimizer, levenberg_marquardt_recomputes_replayed_evaluations_without_residuals) {
  // A history file keeps the terms, not the residuals: such cached points are evaluated again.
  OptimizerSettings s;
  s.algorithm = "levenberg_marquardt";
  s.max_evaluations = 100;
  int calls = 0;
  auto counted = [&](const std::vector<double>& x) {
    ++calls;
    return quadratic(x);
  };
  EvaluationCache fresh;
  const OptimizerResult a = minimize(counted, {1.0, 1.0}, {-2, -2}, {2, 2}, s, fresh);
  EvaluationCache replayed;
  Evaluation start = quadratic({1.0, 1.0});
  start.x = {1.0, 1.0};
  start.residuals.clear();
  replayed.insert(start);
  calls = 0;
  const OptimizerResult b = minimize(counted, {1.0, 1.0}, {-2, -2}, {2, 2}, s, replayed);
  EXPECT_EQ(b.x, a.x);
  EXPECT_EQ(b.cached, 0);
  EXPECT_EQ(calls, a.evaluations);
  // An objective that gives no residuals at all cannot be solved so.
  auto scalar = [](const std::vector<double>& x) {
    Evaluation e = quadratic(x);
    e.residuals.clear();
    return e;
  };
  EvaluationCache cache;
  EXPECT_THROW(minimize(scalar, {1.0, 1.0}, {-2, -2}, {2, 2}, s, cache), InputError);
}

TEST(Optimizer, bad_settings_are_refused) {
  OptimizerSettings s;
  EvaluationCache cache;
  EXPECT_THROW(minimize(quadratic, {0, 0}, {1, -2}, {0, 2}, s, cache), InputError);
  EXPECT_THROW(minimize(quadratic, {NAN, 0}, {-2, -2}, {2, 2}, s, cache), InputError);
  s.algorithm = "bfgs";
  EXPECT_THROW(minimize(quadratic, {0, 0}, {-2, -2}, {2, 2}, s, cache), InputError);
  s.algorithm = "direct_l";
  s.polish = "isres";
  EXPECT_THROW(minimize(quadratic, {0, 0}, {-2, -2}, {2, 2}, s, cache), InputError);
}

}  // namespace
}  // namespace arthro::optimize
