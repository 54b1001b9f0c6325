#include "optimize/sensitivity.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"

namespace arthro::optimize {
namespace {

std::vector<Factor> ishigami_factors() {
  return {{"x1", -M_PI, M_PI, 0}, {"x2", -M_PI, M_PI, 0}, {"x3", -M_PI, M_PI, 0}};
}

Evaluations evaluate(const Design& d, const std::function<std::vector<double>(const std::vector<double>&)>& f, std::vector<std::string> names) {
  Evaluations ev{std::move(names), {}};
  for (const auto& x : d.points) ev.y.push_back(f(x));
  return ev;
}

TEST(Sensitivity, sobol_indices_of_ishigami_within_005_of_exact) {
  StudySettings s;
  s.method = SensitivityMethod::sobol;
  s.samples = 8192;
  s.bootstrap = 200;
  s.seed = 7;
  const Design d = make_design(ishigami_factors(), s);
  ASSERT_EQ(d.points.size(), 8192u * 5);
  const SensitivityResult r = analyse(d, evaluate(d, [](const auto& x) { return std::vector<double>{ishigami(x)}; }, {"y"}));
  const ExactIndices exact = ishigami_indices();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.effects[i].first, exact.first[i], 0.05) << "S1 of x" << i + 1;
    EXPECT_NEAR(r.effects[i].total, exact.total[i], 0.05) << "ST of x" << i + 1;
    EXPECT_LE(r.effects[i].first_low, r.effects[i].first);
    EXPECT_GE(r.effects[i].first_high, r.effects[i].first);
  }
  // The exact values (Saltelli 2008): S1 = 0.314, 0.442, 0; ST = 0.558, 0.442, 0.244.
  EXPECT_NEAR(exact.first[0], 0.3139, 1e-3);
  EXPECT_NEAR(exact.total[2], 0.2437, 1e-3);
}

TEST(Sensitivity, sobol_confidence_interval_covers_the_exact_value) {
  StudySettings s;
  s.method = SensitivityMethod::sobol;
  s.samples = 2048;
  s.bootstrap = 500;
  const Design d = make_design(ishigami_factors(), s);
  const SensitivityResult r = analyse(d, evaluate(d, [](const auto& x) { return std::vector<double>{ishigami(x)}; }, {"y"}));
  const ExactIndices exact = ishigami_indices();
  int covered = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    covered += r.effects[i].total_low <= exact.total[i] && exact.total[i] <= r.effects[i].total_high;
    EXPECT_GT(r.effects[i].total_high - r.effects[i].total_low, 0.0);
  }
  EXPECT_GE(covered, 2);  // 95 % intervals: at most one miss of three is plausible
}

TEST(Sensitivity, morris_elementary_effects_of_a_linear_model_are_its_slopes_times_range) {
  StudySettings s;
  s.method = SensitivityMethod::morris;
  s.samples = 20;
  const std::vector<Factor> f{{"a", 0, 2, 1}, {"b", -1, 1, 0}, {"c", 10, 20, 15}};
  const Design d = make_design(f, s);
  ASSERT_EQ(d.points.size(), 20u * 4);
  const SensitivityResult r =
      analyse(d, evaluate(d, [](const auto& x) { return std::vector<double>{3 * x[0] - 5 * x[1] + 0 * x[2]}; }, {"y"}));
  EXPECT_NEAR(r.effects[0].mu, 3 * 2, 1e-9);
  EXPECT_NEAR(r.effects[1].mu, -5 * 2, 1e-9);
  EXPECT_NEAR(r.effects[1].mu_star, 10, 1e-9);
  EXPECT_NEAR(r.effects[2].mu_star, 0, 1e-12);
  EXPECT_NEAR(r.effects[0].sigma, 0, 1e-9);
  EXPECT_EQ(r.effects[0].effects, 20);
  // Every trajectory gives the same effect: μ*'s interval closes on it.
  EXPECT_NEAR(r.effects[1].mu_star_low, 10, 1e-9);
  EXPECT_NEAR(r.effects[1].mu_star_high, 10, 1e-9);
}

// μ*'s bootstrap interval holds μ* and narrows as 1 / sqrt(r): ten times the trajectories, about
// a third of the width.
TEST(Sensitivity, morris_mu_star_interval_narrows_with_the_trajectories) {
  StudySettings s;
  s.method = SensitivityMethod::morris;
  s.bootstrap = 400;
  const std::vector<Factor> f{{"a", 0, 1, 0.5}, {"b", 0, 1, 0.5}};
  auto width = [&](int trajectories) {
    s.samples = trajectories;
    const Design d = make_design(f, s);
    const SensitivityResult r = analyse(d, evaluate(d, [](const auto& x) { return std::vector<double>{x[0] * x[1] + std::sin(6 * x[0])}; }, {"y"}));
    EXPECT_LE(r.effects[0].mu_star_low, r.effects[0].mu_star);
    EXPECT_GE(r.effects[0].mu_star_high, r.effects[0].mu_star);
    return r.effects[0].mu_star_high - r.effects[0].mu_star_low;
  };
  const double few = width(40), many = width(400);
  EXPECT_GT(few, 0.0);
  EXPECT_NEAR(many / few, 1 / std::sqrt(10.0), 0.15);
}

TEST(Sensitivity, morris_sigma_shows_interaction) {
  StudySettings s;
  s.method = SensitivityMethod::morris;
  s.samples = 30;
  const std::vector<Factor> f{{"a", 0, 1, 0.5}, {"b", 0, 1, 0.5}};
  const Design d = make_design(f, s);
  const SensitivityResult r = analyse(d, evaluate(d, [](const auto& x) { return std::vector<double>{x[0] * x[1]}; }, {"y"}));
  EXPECT_GT(r.effects[0].sigma, 0.1);
}

TEST(Sensitivity, local_elasticity_of_a_power_law_is_its_exponent) {
  StudySettings s;
  s.method = SensitivityMethod::local;
  s.step_fraction = 1e-4;
  const std::vector<Factor> f{{"a", 1, 3, 2}, {"b", 1, 3, 1.5}};
  const Design d = make_design(f, s);
  ASSERT_EQ(d.points.size(), 5u);
  const SensitivityResult r =
      analyse(d, evaluate(d, [](const auto& x) { return std::vector<double>{std::pow(x[0], 2) * std::pow(x[1], -0.5)}; }, {"y"}));
  EXPECT_NEAR(r.effects[0].elasticity, 2.0, 1e-6);
  EXPECT_NEAR(r.effects[1].elasticity, -0.5, 1e-6);
  EXPECT_NEAR(r.effects[0].range_effect, r.effects[0].derivative * 2, 1e-12);
}

TEST(Sensitivity, local_step_at_a_bound_is_one_sided) {
  StudySettings s;
  s.method = SensitivityMethod::local;
  s.step_fraction = 0.01;
  const Design d = make_design({{"a", 0, 1, 1}}, s);
  const SensitivityResult r = analyse(d, evaluate(d, [](const auto& x) { return std::vector<double>{4 * x[0]}; }, {"y"}));
  EXPECT_NEAR(r.effects[0].derivative, 4, 1e-9);
  EXPECT_LE(d.points[2][0], 1.0);
}

TEST(Sensitivity, shards_partition_the_design_and_merge_to_the_single_run) {
  StudySettings s;
  s.method = SensitivityMethod::sobol;
  s.samples = 64;
  s.bootstrap = 50;
  const Design d = make_design(ishigami_factors(), s);
  auto f = [](const std::vector<double>& x) { return std::vector<double>{ishigami(x), x[0] + x[1]}; };
  const Evaluations whole = evaluate(d, f, {"y", "z"});
  Evaluations merged{{"y", "z"}, std::vector<std::vector<double>>(d.points.size())};
  std::vector<int> seen(d.points.size(), 0);
  for (int i = 1; i <= 7; ++i)
    for (std::size_t p : shard_points(d.points.size(), {i, 7})) {
      merged.y[p] = f(d.points[p]);
      ++seen[p];
    }
  for (int c : seen) ASSERT_EQ(c, 1);
  const SensitivityResult a = analyse(d, whole), b = analyse(d, merged);
  ASSERT_EQ(a.effects.size(), b.effects.size());
  for (std::size_t i = 0; i < a.effects.size(); ++i) {
    EXPECT_EQ(a.effects[i].first, b.effects[i].first);
    EXPECT_EQ(a.effects[i].total_high, b.effects[i].total_high);
  }
}

TEST(Sensitivity, same_settings_give_the_same_design_and_hash) {
  StudySettings s;
  s.method = SensitivityMethod::morris;
  s.samples = 5;
  const Design a = make_design(ishigami_factors(), s), b = make_design(ishigami_factors(), s);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.hash, b.hash);
  s.seed = 2;
  EXPECT_NE(make_design(ishigami_factors(), s).hash, a.hash);
}

TEST(Sensitivity, failed_points_drop_their_sobol_rows) {
  StudySettings s;
  s.method = SensitivityMethod::sobol;
  s.samples = 512;
  s.bootstrap = 20;
  const Design d = make_design(ishigami_factors(), s);
  Evaluations ev = evaluate(d, [](const auto& x) { return std::vector<double>{ishigami(x)}; }, {"y"});
  ev.y[3][0] = std::nan("");
  ev.y[40][0] = std::nan("");
  const SensitivityResult r = analyse(d, ev);
  EXPECT_EQ(r.failed_points, 2);
  EXPECT_EQ(r.samples_used, 510);
}

// y = a·u1 + b·u1·u2 + c·u3² with u the factors mapped onto [−1, 1]: a polynomial of degree 2,
// so an expansion of degree 2 is exact, and so are its indices. With Var(u) = 1/3,
// Var(u1·u2) = 1/9 and Var(u²) = 4/45 (the three terms are uncorrelated):
//   S1 = (a²/3) / V, S2 = 0, S3 = (4c²/45) / V; T1 = (a²/3 + b²/9) / V, T2 = (b²/9) / V, T3 = S3.
TEST(Sensitivity, pce_indices_of_a_polynomial_are_exact) {
  const double a = 1.5, b = 2.0, c = -1.0;
  const std::vector<Factor> factors{{"u1", 2, 6, 0}, {"u2", -10, 0, 0}, {"u3", 0.5, 1.5, 0}};
  StudySettings s;
  s.method = SensitivityMethod::pce;
  s.degree = 2;
  s.samples = 25;
  s.bootstrap = 50;
  const Design d = make_design(factors, s);
  ASSERT_EQ(d.points.size(), 25u);
  auto unit = [&](const std::vector<double>& x, std::size_t i) { return 2 * (x[i] - factors[i].lower) / (factors[i].upper - factors[i].lower) - 1; };
  const SensitivityResult r = analyse(d, evaluate(d, [&](const auto& x) {
    const double u1 = unit(x, 0), u2 = unit(x, 1), u3 = unit(x, 2);
    return std::vector<double>{a * u1 + b * u1 * u2 + c * u3 * u3};
  }, {"y"}));
  EXPECT_EQ(r.terms, 10);
  const double v1 = a * a / 3, v12 = b * b / 9, v3 = c * c * 4 / 45, v = v1 + v12 + v3;
  const double first[3] = {v1 / v, 0, v3 / v}, total[3] = {(v1 + v12) / v, v12 / v, v3 / v};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.effects[i].first, first[i], 1e-10) << "S1 of u" << i + 1;
    EXPECT_NEAR(r.effects[i].total, total[i], 1e-10) << "ST of u" << i + 1;
    // Every resample fits the polynomial exactly too: the intervals close on the value.
    EXPECT_NEAR(r.effects[i].total_low, total[i], 1e-9);
    EXPECT_NEAR(r.effects[i].total_high, total[i], 1e-9);
  }
  EXPECT_NEAR(r.output_variance[0], v, 1e-10);
  EXPECT_NEAR(r.output_mean[0], c / 3, 1e-10);
  EXPECT_NEAR(r.loo_q2[0], 1.0, 1e-10);
}

TEST(Sensitivity, pce_indices_of_ishigami_within_002_of_exact_from_600_points) {
  StudySettings s;
  s.method = SensitivityMethod::pce;
  s.degree = 8;
  s.samples = 600;
  s.bootstrap = 20;
  const Design d = make_design(ishigami_factors(), s);
  const SensitivityResult r = analyse(d, evaluate(d, [](const auto& x) { return std::vector<double>{ishigami(x)}; }, {"y"}));
  const ExactIndices exact = ishigami_indices();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.effects[i].first, exact.first[i], 0.02) << "S1 of x" << i + 1;
    EXPECT_NEAR(r.effects[i].total, exact.total[i], 0.02) << "ST of x" << i + 1;
  }
  EXPECT_GT(r.loo_q2[0], 0.99);
  // A degree too low for the function says so in its leave-one-out accuracy.
  s.degree = 2;
  const Design low = make_design(ishigami_factors(), s);
  const SensitivityResult rl = analyse(low, evaluate(low, [](const auto& x) { return std::vector<double>{ishigami(x)}; }, {"y"}));
  EXPECT_LT(rl.loo_q2[0], 0.5);
}

TEST(Sensitivity, pce_design_is_a_latin_hypercube_and_failed_points_are_left_out) {
  StudySettings s;
  s.method = SensitivityMethod::pce;
  s.degree = 2;
  s.samples = 40;
  s.bootstrap = 10;
  const Design d = make_design(ishigami_factors(), s);
  for (std::size_t i = 0; i < 3; ++i) {  // one point in each of the 40 strata of every factor
    std::vector<int> count(40, 0);
    for (const auto& x : d.points) ++count[static_cast<std::size_t>((x[i] + M_PI) / (2 * M_PI) * 40)];
    for (int n : count) EXPECT_EQ(n, 1);
  }
  // The degree changes the analysis, not the points.
  StudySettings other = s;
  other.degree = 3;
  EXPECT_EQ(make_design(ishigami_factors(), other).hash, d.hash);
  EXPECT_EQ(make_design(ishigami_factors(), other).points, d.points);
  Evaluations ev = evaluate(d, [](const auto& x) { return std::vector<double>{x[0] + 2 * x[1]}; }, {"y"});
  ev.y[5][0] = std::nan("");
  const SensitivityResult r = analyse(d, ev);
  EXPECT_EQ(r.failed_points, 1);
  EXPECT_EQ(r.samples_used, 39);
  EXPECT_NEAR(r.effects[1].first, 0.8, 1e-10);  // Var 1 : 4
  // Fewer successful points than terms: nothing to estimate.
  for (std::size_t p = 0; p < 31; ++p) ev.y[p][0] = std::nan("");
  EXPECT_THROW(analyse(d, ev), ProcessError);
}

TEST(Sensitivity, bad_settings_are_refused) {
  StudySettings s;
  EXPECT_THROW(make_design({}, s), InputError);
  EXPECT_THROW(make_design({{"a", 1, 1, 1}}, s), InputError);
  EXPECT_NO_THROW(make_design({{"a", 0, 1, 2}}, s));  // the nominal matters to the local method only
  s.method = SensitivityMethod::local;
  EXPECT_THROW(make_design({{"a", 0, 1, 2}}, s), InputError);
  s.method = SensitivityMethod::morris;
  s.levels = 3;
  EXPECT_THROW(make_design({{"a", 0, 1, 0.5}}, s), InputError);
  EXPECT_THROW(parse_sensitivity_method("sobel"), InputError);
  EXPECT_EQ(parse_sensitivity_method("pce"), SensitivityMethod::pce);
  s.method = SensitivityMethod::pce;
  s.degree = 3;
  s.samples = 20;  // three factors of degree 3: 20 terms
  EXPECT_EQ(pce_terms(3, 3), 20u);
  EXPECT_THROW(make_design(ishigami_factors(), s), InputError);
  s.samples = 21;
  EXPECT_NO_THROW(make_design(ishigami_factors(), s));
  s.degree = 0;
  EXPECT_THROW(make_design(ishigami_factors(), s), InputError);
  EXPECT_THROW(parse_shard("0/3"), InputError);
  EXPECT_THROW(parse_shard("4/3"), InputError);
  EXPECT_THROW(parse_shard("2-3"), InputError);
  EXPECT_THROW(parse_shard("1/3x"), InputError);
  EXPECT_EQ(parse_shard("2/3").index, 2);
}

}  // namespace
}  // namespace arthro::optimize
