// The validation scenes against the targets, asserted on the recorded motion.
#include "sim/validation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "common/units.h"

namespace arthro::sim {
namespace {

const Metric& find(const SceneResult& r, const std::string& name, const std::string& case_label) {
  for (const auto& m : r.metrics)
    if (m.name == name && m.case_label == case_label) return m;
  throw std::runtime_error("no metric " + name + " for " + case_label);
}

SceneResult run(const std::string& scene, std::map<std::string, std::vector<double>> overrides = {}) {
  Progress progress;
  SceneResult r = run_scene(scene, overrides, progress);
  EXPECT_TRUE(progress.warnings().empty());
  return r;
}

TEST(Validation, mass_spring_period_decay_and_energy_meet_the_targets) {
  const SceneResult r = run("mass-spring");
  EXPECT_TRUE(r.pass());
  const Metric& period = find(r, "period_s", "damping_Ns_per_m=0");
  EXPECT_NEAR(period.expected, 2 * kPi * std::sqrt(25.0 / 100.0), 1e-12);
  EXPECT_LE(period.error_rel, 1e-3);
  for (const char* c : {"damping_Ns_per_m=10", "damping_Ns_per_m=20", "damping_Ns_per_m=50"}) {
    EXPECT_LE(find(r, "period_s", c).error_rel, 1e-3) << c;
    EXPECT_LE(find(r, "trajectory_error_5_periods_mm", c).error_rel, 0.01) << c;
  }
  EXPECT_LE(find(r, "energy_drift_10_periods", "damping_Ns_per_m=0").value, 5e-3);
  EXPECT_LE(find(r, "overshoot_mm", "damping_Ns_per_m=100").value, 1e-3 * 100);
}

TEST(Validation, overrides_are_checked_against_their_own_analytic_solution) {
  const SceneResult r = run("mass-spring", {{"mass_kg", {4}}, {"damping_Ns_per_m", {0}}});
  const Metric& period = find(r, "period_s", "damping_Ns_per_m=0");
  EXPECT_NEAR(period.expected, 2 * kPi * std::sqrt(4.0 / 100.0), 1e-12);
  EXPECT_LE(period.error_rel, 1e-3);
  ASSERT_EQ(r.parameters.at("mass_kg").front(), 4);
}

TEST(Validation, restitution_ratio_per_bounce_and_no_energy_gain) {
  const SceneResult r = run("restitution");
  EXPECT_TRUE(r.pass());
  for (const char* c : {"restitution=0", "restitution=0.5", "restitution=1"}) EXPECT_LE(std::abs(find(r, "speed_ratio_worst", c).value - find(r, "speed_ratio_worst", c).expected), 0.02) << c;
  EXPECT_LE(find(r, "apex_height_change_mm", "restitution=1").error_rel, 0.01);
}

TEST(Validation, restitution_without_split_impulse_gains_energy_as_the_thesis_saw) {
  // The experiment must be able to fail: Bullet's default penetration recovery adds energy.
  const SceneResult r = run("restitution", {{"restitution", {1}}, {"split_impulse", {0}}});
  EXPECT_FALSE(r.pass());
  EXPECT_GT(find(r, "speed_ratio_worst", "restitution=1").value, 1.02);
}

TEST(Validation, incline_accelerates_slides_and_sticks_as_coulomb_friction_says) {
  const SceneResult r = run("incline");
  EXPECT_TRUE(r.pass());
  const Metric& free = find(r, "acceleration_m_per_s2", "friction=0");
  EXPECT_NEAR(free.expected, 9.81 * 0.5, 1e-12);
  EXPECT_LE(free.error_rel, 5e-3);
  const Metric& sliding = find(r, "acceleration_m_per_s2", "friction=0.3");
  EXPECT_NEAR(sliding.expected, 9.81 * (0.5 - 0.3 * std::cos(30 * kDegToRad)), 1e-12);
  EXPECT_LE(sliding.error_rel, 1e-2);
  EXPECT_LT(find(r, "slide_distance_mm", "friction=0.8").value, 1.0);
}

TEST(Validation, chains_settle_on_the_geodesic_and_the_error_falls_with_segments) {
  for (const char* scene : {"wrap-cylinder", "wrap-sphere"}) {
    const SceneResult r = run(scene);
    EXPECT_TRUE(r.pass()) << scene;
    double previous = 1;
    for (int n : {10, 20, 40}) {
      const Metric& m = find(r, "path_length_mm", "segments=" + std::to_string(n));
      EXPECT_LE(m.error_rel, 0.01) << scene << " " << n;
      EXPECT_LT(m.error_rel, previous) << scene << " " << n;
      previous = m.error_rel;
      EXPECT_LE(find(r, "wrapped_nodes_off_surface_mm", "segments=" + std::to_string(n)).value, 0.1) << scene << " " << n;
    }
  }
}

TEST(Validation, equilibrium_chains_rest_on_the_geodesic_and_the_error_falls_with_nodes) {
  for (const char* scene : {"wrap-cylinder-equilibrium", "wrap-sphere-equilibrium"}) {
    const SceneResult r = run(scene);
    EXPECT_TRUE(r.pass()) << scene;
    EXPECT_EQ(r.model, "equilibrium");
    double previous = 1;
    for (int n : {10, 20, 40}) {
      const Metric& m = find(r, "path_length_mm", "nodes=" + std::to_string(n));
      EXPECT_LE(m.error_rel, 0.01) << scene << " " << n;
      EXPECT_LT(m.error_rel, previous) << scene << " " << n;
      previous = m.error_rel;
      EXPECT_LE(find(r, "wrapped_nodes_off_surface_mm", "nodes=" + std::to_string(n)).value, 0.1) << scene << " " << n;
    }
  }
  Progress p;
  EXPECT_THROW(run_scene("wrap-cylinder-equilibrium", {{"offset_mm", {40}}}, p), InputError);  // nothing to wrap
  EXPECT_THROW(run_scene("wrap-sphere-equilibrium", {{"segment_mass_kg", {0.1}}}, p), InputError);  // the dynamic scene's key
}

// Every metric of the scene agrees between the two settings to a tenth of its tolerance
// (errors are relative to the metric's scale), and passes or fails alike.
void expect_same_results(const char* scene, const std::map<std::string, std::vector<double>>& a_set,
                         const std::map<std::string, std::vector<double>>& b_set) {
  const SceneResult a = run(scene, a_set), b = run(scene, b_set);
  ASSERT_EQ(a.metrics.size(), b.metrics.size());
  for (std::size_t i = 0; i < a.metrics.size(); ++i) {
    EXPECT_NEAR(a.metrics[i].error_rel, b.metrics[i].error_rel, 0.1 * a.metrics[i].tolerance) << scene << " " << a.metrics[i].name << " " << a.metrics[i].case_label;
    EXPECT_EQ(a.metrics[i].pass, b.metrics[i].pass);
  }
}

TEST(Validation, results_do_not_depend_on_the_bullet_length_scale) {
  for (const char* scene : {"mass-spring", "restitution", "incline", "wrap-cylinder"}) expect_same_results(scene, {{"length_scale", {10}}}, {{"length_scale", {1000}}});
}

TEST(Validation, results_do_not_depend_on_the_collision_margin) {
  for (const char* scene : {"restitution", "incline", "wrap-cylinder"}) expect_same_results(scene, {{"margin_mm", {0.01}}}, {{"margin_mm", {0.5}}});
}

TEST(Validation, unknown_scene_key_and_non_physical_values_are_input_errors) {
  Progress p;
  EXPECT_THROW(run_scene("pendulum", {}, p), InputError);
  EXPECT_THROW(run_scene("mass-spring", {{"mass", {1}}}, p), InputError);
  EXPECT_THROW(run_scene("mass-spring", {{"mass_kg", {-1}}}, p), InputError);
  EXPECT_THROW(run_scene("restitution", {{"restitution", {1.2}}}, p), InputError);
  EXPECT_THROW(run_scene("incline", {{"time_step_s", {0}}}, p), InputError);
  EXPECT_THROW(run_scene("incline", {{"mass_kg", {1, 2}}}, p), InputError);  // not a list key
  EXPECT_THROW(run_scene("mass-spring", {{"amplitude_mm", {5000}}}, p), InputError);  // the spring would go slack
  EXPECT_THROW(run_scene("wrap-sphere", {{"offset_mm", {40}}}, p), InputError);  // nothing to wrap
}

// The equilibrium model's scenes (sim/equilibrium_scenes.h).

TEST(Validation, a_sphere_in_an_elastic_layer_carries_the_elastic_foundation_force) {
  const SceneResult r = run("sphere-layer");
  EXPECT_EQ(r.model, "equilibrium");
  EXPECT_TRUE(r.pass());
  ASSERT_EQ(r.metrics.size(), 12u);  // three loads, two laws: force and indentation
  for (const Metric& m : r.metrics) EXPECT_LE(m.error_rel, 0.01) << m.name << " " << m.case_label;
  // The two laws differ where the layer is crushed: the nonlinear one indents less.
  EXPECT_LT(find(r, "indentation_mm", "nonlinear load_N=100").value, find(r, "indentation_mm", "linear load_N=100").value);
  // The formula is checked, not copied: a coarser sphere misses it by more.
  const SceneResult coarse = run("sphere-layer", {{"sphere_levels", {2}}, {"law", {0}}, {"loads_N", {10}}});
  EXPECT_GT(find(coarse, "force_at_indentation_N", "linear load_N=10").error_rel, find(r, "force_at_indentation_N", "linear load_N=10").error_rel);
}

TEST(Validation, a_ligament_stretches_along_blankevoorts_curve_toe_and_linear) {
  const SceneResult r = run("ligament-curve");
  EXPECT_TRUE(r.pass());
  // In the toe (below k eps_t / 2 = 9 N) the strain goes as the root of the load.
  const Metric& toe = find(r, "strain", "load_N=2");
  EXPECT_NEAR(toe.expected, std::sqrt(2 * 0.06 * 2 / 300.0), 1e-12);
  EXPECT_LE(toe.error_rel, 1e-6);
  EXPECT_NEAR(find(r, "strain", "load_N=50").expected, 50 / 300.0 + 0.03, 1e-12);
  // A linear spring (toe 0) is the same scene's limit.
  const SceneResult linear = run("ligament-curve", {{"toe_strain", {0}}, {"loads_N", {3}}});
  EXPECT_TRUE(linear.pass());
  EXPECT_NEAR(linear.metrics[0].value, 0.01, 1e-7);
}

TEST(Validation, a_torsion_pendulum_comes_to_the_analytic_balance) {
  const SceneResult r = run("torsion-pendulum");
  EXPECT_TRUE(r.pass());
  for (const Metric& m : r.metrics) EXPECT_LE(std::abs(m.value - m.expected), 1e-6) << m.case_label;
  // Gravity pulls the bob back from the spring's rest angle.
  const Metric& m = find(r, "angle_rad", "target_deg=90");
  EXPECT_LT(m.expected, 90 * kDegToRad - 0.1);
}

TEST(Validation, a_cylinder_in_its_groove_turns_about_a_fixed_axis) {
  const SceneResult r = run("cylinder-groove", {{"max_flexion_deg", {60}}});
  EXPECT_TRUE(r.pass());
  EXPECT_LE(find(r, "axis_off_centre_mm", "segments=256").value, 0.01);
  EXPECT_LE(find(r, "valgus_varus_range_deg", "segments=256").value, 0.01);
}

TEST(Validation, a_ball_in_its_socket_turns_about_the_socket_centre) {
  const SceneResult r = run("ball-socket", {{"max_flexion_deg", {40}}, {"sphere_levels", {5}}});
  EXPECT_TRUE(r.pass());
  EXPECT_LE(find(r, "axis_off_centre_mm", "load_N=50").value, 0.01);
  // The field's bias is what is left of the error: at twice the spacing the axis is farther off.
  const SceneResult coarse = run("ball-socket", {{"max_flexion_deg", {40}}, {"sphere_levels", {5}}, {"field_spacing_mm", {0.5}}});
  EXPECT_GT(find(coarse, "axis_off_centre_mm", "load_N=50").value, 2 * find(r, "axis_off_centre_mm", "load_N=50").value);
}

TEST(Validation, the_equilibrium_scenes_take_their_own_keys_only) {
  Progress p;
  EXPECT_THROW(run_scene("sphere-layer", {{"time_step_s", {1e-3}}}, p), InputError);  // an engine key
  EXPECT_THROW(run_scene("sphere-layer", {{"poisson_ratio", {0.5}}}, p), InputError);
  EXPECT_THROW(run_scene("torsion-pendulum", {{"mass_kg", {0}}}, p), InputError);
  EXPECT_THROW(run_scene("torsion-pendulum", {{"stiffness_Nm_per_rad", {1}}}, p), InputError);  // below m g L: several balances
  EXPECT_THROW(run_scene("sphere-layer", {{"loads_N", {1e5}}}, p), InputError);                 // through the layers
}

}  // namespace
}  // namespace arthro::sim
