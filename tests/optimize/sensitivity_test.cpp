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
  EXPECT_THROW(parse_shard("0/3"), InputError);
  EXPECT_THROW(parse_shard("4/3"), InputError);
  EXPECT_THROW(parse_shard("2-3"), InputError);
  EXPECT_THROW(parse_shard("1/3x"), InputError);
  EXPECT_EQ(parse_shard("2/3").index, 2);
}

}  // namespace
}  // namespace arthro::optimize
