// The engine behind sim::World: frames and units round-trip, loads and contacts act as
// specified, runs are deterministic, and a diverging run ends in a ProcessError.
#include "sim/world.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <memory>

#include "common/error.h"
#include "mesh/signed_distance.h"
#include "support/shapes.h"

namespace arthro::sim {
namespace {

Body ball(double radius, double mass, double z) {
  Body b;
  b.name = "ball";
  b.shape.kind = ShapeKind::sphere;
  b.shape.radius_m = radius;
  b.mass_kg = mass;
  b.I_com_B = Eigen::Matrix3d::Identity() * 0.4 * mass * radius * radius;
  b.X_WB.translation() = Eigen::Vector3d(0, 0, z);
  return b;
}

Body ground() {
  Body g;
  g.name = "ground";
  g.fixed = true;
  g.shape.kind = ShapeKind::plane;
  g.material.friction = 1;
  g.material.restitution = 1;
  return g;
}

void run_for(World& w, double seconds) {
  const long n = std::lround(seconds / w.model().solver.time_step_s);
  for (long i = 0; i < n; ++i) w.step();
}

TEST(World, free_body_keeps_its_mesh_frame_pose_through_the_principal_frame) {
  // A box mesh whose centre of mass is off the origin and whose principal axes are rotated.
  TriMesh box = test::box(Eigen::Vector3d(0.01, 0.02, 0.03), Eigen::Vector3d(0.05, 0.12, 0.04));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  for (Eigen::Index v = 0; v < box.num_vertices(); ++v) box.V.row(v) = (R * box.V.row(v).transpose()).transpose();
  Model model;
  model.gravity_W.setZero();
  Body b = body_from_mesh("box", box, 1000, sphere_shell(box, 0.001, 0));
  b.X_WB.translation() = Eigen::Vector3d(0.3, -0.2, 0.1);
  b.X_WB.linear() = Eigen::AngleAxisd(-1.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  model.bodies.push_back(b);
  World w(model);
  EXPECT_LT((w.state().bodies[0].X_WB.matrix() - b.X_WB.matrix()).norm(), 1e-12);
  run_for(w, 0.1);
  EXPECT_LT((w.state().bodies[0].X_WB.matrix() - b.X_WB.matrix()).norm(), 1e-12);
}

TEST(World, constant_force_and_body_torque_accelerate_as_newton_says) {
  Model model;
  model.gravity_W.setZero();
  Body b = ball(0.05, 0.5, 0);
  b.I_com_B = Eigen::Vector3d(0.001, 0.002, 0.003).asDiagonal();
  b.shape.kind = ShapeKind::box;
  b.shape.half_extents_m = Eigen::Vector3d(0.05, 0.04, 0.03);
  model.bodies.push_back(b);
  Load push;
  push.body = 0;
  push.force_N = Eigen::Vector3d(2, 0, 0);
  model.loads.push_back(push);
  Load twist;
  twist.body = 0;
  twist.torque_Nm = Eigen::Vector3d(0, 0, 3e-4);
  twist.frame = LoadFrame::body;
  model.loads.push_back(twist);
  World w(model);
  run_for(w, 1.0);
  // x = a t^2 / 2 with a = F / m = 4 m/s^2; semi-implicit Euler is off by h / t.
  EXPECT_NEAR(w.state().bodies[0].X_WB.translation().x(), 2.0, 2.0 * 2e-3);
  EXPECT_NEAR(w.state().bodies[0].v_W_com.x(), 4.0, 1e-9);
  // Spin about the body's z axis (a principal axis): w = tau / I t = 0.1 rad/s.
  EXPECT_NEAR(w.state().bodies[0].w_W.z(), 0.1, 1e-9);
}

TEST(World, muscle_pulls_with_activation_times_max_force_and_loads_follow_their_profile) {
  // A slack muscle (no passive tension) on a free 1 kg ball, activation ramping 0 -> 1 over
  // 1 s: the ball's velocity after 1 s is the impulse of a(t) F_max, F_max / 2 N s.
  Model model;
  model.gravity_W.setZero();
  Body b = ball(0.01, 1.0, 0.0);
  b.X_WB.translation() = Eigen::Vector3d(0.2, 0, 0);
  model.bodies.push_back(b);
  Tissue m;
  m.name = "biceps";
  m.kind = TissueKind::muscle;
  m.origin = {-1, Eigen::Vector3d::Zero()};
  m.insertion = {0, Eigen::Vector3d::Zero()};
  m.slack_length_m = 1.0;
  m.stiffness_N_per_m = 100;
  m.max_isometric_force_N = 0.1;
  m.activation.points = {{0.0, 0.0}, {1.0, 1.0}};
  model.tissues.push_back(m);
  // A push along +x (away from the origin) that switches off after 0.5 s.
  Load push;
  push.force_N = Eigen::Vector3d(2, 0, 0);
  push.profile.points = {{0.5, 1.0}, {0.5 + 1e-9, 0.0}};
  model.loads.push_back(push);
  World w(model);
  run_for(w, 1.0);
  const State& s = w.state();
  EXPECT_NEAR(s.tissues[0].activation, 1.0, 1e-9);
  EXPECT_NEAR(s.tissues[0].tension_N, 0.1, 1e-12);
  // 2 N for 0.5 s out, 0.05 N s of muscle impulse back (both along x).
  EXPECT_NEAR(s.bodies[0].v_W_com.x(), 1.0 - 0.05, 3e-3);  // a step either side of the switch
  EXPECT_LT(s.tissues[0].length_m, 1.0);  // still slack: no passive tension
}

TEST(World, soft_contact_rests_at_the_penetration_its_stiffness_gives) {
  for (double k : {2e4, 1e5}) {
    Model model;
    model.solver.split_impulse = false;
    model.bodies.push_back(ground());
    Body b = ball(0.02, 1.0, 0.02);
    b.material.contact_stiffness_N_per_m = k;
    b.material.contact_damping_Ns_per_m = 2 * std::sqrt(k * 1.0);
    model.bodies.push_back(b);
    World w(model);
    run_for(w, 1.0);
    const double penetration = 0.02 - w.state().bodies[1].X_WB.translation().z();
    EXPECT_NEAR(penetration / (9.81 / k), 1.0, 0.05) << "k = " << k;
  }
}

// A wrapping band of `nodes` nodes (10 g each, heavily damped) from origin to insertion, its
// initial path through `via` (world frame).
Tissue band(Attachment origin, Attachment insertion, const Eigen::Vector3d& via, int nodes) {
  Tissue t;
  t.name = "band";
  t.origin = origin;
  t.insertion = insertion;
  t.via = {{-1, via}};
  t.nodes = nodes;
  t.node_mass_kg = 0.01;
  t.stiffness_N_per_m = 40;
  t.slack_length_m = 0.08;
  t.damping_Ns_per_m = 0.1;
  t.node_damping = 0.9;
  return t;
}

// A band wrapping a fixed cylinder from a world point to a free ball (which is pulled onto
// the cylinder), or to a second world point when `fixed_ends`.
State run_wrap_chain(int steps, bool fixed_ends = false) {
  Model model;
  model.gravity_W.setZero();
  Body cyl;
  cyl.name = "cylinder";
  cyl.fixed = true;
  cyl.shape.kind = ShapeKind::cylinder;
  cyl.shape.radius_m = 0.02;
  cyl.shape.half_extents_m = Eigen::Vector3d(0.02, 0.02, 0.1);
  model.bodies.push_back(cyl);
  Body b = ball(0.01, 0.2, 0.0);
  b.X_WB.translation() = Eigen::Vector3d(0.05, 0.0, 0.0);
  model.bodies.push_back(b);
  model.tissues.push_back(band(Attachment{-1, Eigen::Vector3d(-0.06, 0.0, 0.01)},
                               fixed_ends ? Attachment{-1, Eigen::Vector3d(0.06, 0.0, -0.01)} : Attachment{1, Eigen::Vector3d::Zero()},
                               Eigen::Vector3d(0, 0.04, 0), 12));
  World w(model);
  for (int i = 0; i < steps; ++i) w.step();
  return w.state();
}

TEST(World, same_model_gives_bit_identical_states) {
  const State a = run_wrap_chain(400), b = run_wrap_chain(400);
  ASSERT_EQ(a.bodies.size(), b.bodies.size());
  for (std::size_t i = 0; i < a.bodies.size(); ++i) {
    EXPECT_EQ(std::memcmp(a.bodies[i].X_WB.data(), b.bodies[i].X_WB.data(), sizeof(double) * 16), 0);
    EXPECT_EQ(std::memcmp(a.bodies[i].v_W_com.data(), b.bodies[i].v_W_com.data(), sizeof(double) * 3), 0);
  }
  ASSERT_EQ(a.tissues[0].p_W_nodes.size(), 12u);
  for (std::size_t n = 0; n < 12; ++n) EXPECT_EQ(std::memcmp(a.tissues[0].p_W_nodes[n].data(), b.tissues[0].p_W_nodes[n].data(), sizeof(double) * 3), 0);
  EXPECT_EQ(a.tissues[0].tension_N, b.tissues[0].tension_N);
  EXPECT_GT(a.tissues[0].tension_N, 0.0);
}

TEST(World, tissue_reports_length_tension_and_equal_opposite_end_forces) {
  const State s = run_wrap_chain(3000, /*fixed_ends=*/true);
  const TissueState& t = s.tissues[0];
  ASSERT_GT(t.length_m, 0.08);
  // Settled and frictionless: the same tension everywhere, k (length - slack), at both ends.
  EXPECT_NEAR(t.tension_N, 40 * (t.length_m - 0.08), 1e-3 * t.tension_N);
  EXPECT_NEAR(t.f_W_origin.norm(), t.tension_N, 5e-3 * t.tension_N);
  EXPECT_NEAR(t.f_W_insertion.norm(), t.tension_N, 5e-3 * t.tension_N);
  // Each end is pulled towards the chain.
  EXPECT_GT(t.f_W_origin.dot(t.p_W_nodes.front() - Eigen::Vector3d(-0.06, 0.0, 0.01)), 0.0);
  EXPECT_GT(t.f_W_insertion.dot(t.p_W_nodes.back() - Eigen::Vector3d(0.06, 0.0, -0.01)), 0.0);
}

// A band of one segment through a via point (a frictionless pulley fixed in the world): the ball
// it holds comes to rest under the via point, not under the origin, with the band's whole length
// at slack + weight / k.
TEST(World, one_segment_band_runs_through_its_via_point) {
  Model model;
  Body b = ball(0.005, 0.2, -0.05);
  b.X_WB.translation().x() = 0.01;
  b.linear_damping = 0.9;  // the swing about the via point settles
  model.bodies.push_back(b);
  Tissue t;
  t.name = "band";
  t.origin = {-1, Eigen::Vector3d(-0.1, 0.0, 0.0)};
  t.insertion = {0, Eigen::Vector3d::Zero()};
  t.via = {{-1, Eigen::Vector3d::Zero()}};
  t.stiffness_N_per_m = 200;
  t.slack_length_m = 0.12;
  t.damping_Ns_per_m = 2;
  model.tissues.push_back(t);
  World w(model);
  run_for(w, 4.0);
  const State& s = w.state();
  const double weight = 0.2 * 9.81;
  EXPECT_NEAR(s.bodies[0].X_WB.translation().x(), 0.0, 5e-4);  // (under the origin: -0.1)
  EXPECT_NEAR(s.bodies[0].X_WB.translation().z(), -(0.12 + weight / 200 - 0.1), 1e-4);
  EXPECT_NEAR(s.tissues[0].tension_N, weight, 1e-3 * weight);
  EXPECT_NEAR(s.tissues[0].length_m, 0.12 + weight / 200, 1e-5);
  ASSERT_EQ(s.tissues[0].p_W_nodes.size(), 1u);  // the via point, as the equilibrium model records it
  EXPECT_LT(s.tissues[0].p_W_nodes[0].norm(), 1e-12);
  // The origin is pulled along the first segment (towards the via point).
  EXPECT_GT(s.tissues[0].f_W_origin.x(), 0.99 * weight);
}

TEST(World, unstable_spring_ends_in_process_error_naming_it_and_the_time) {
  Model model;
  model.gravity_W.setZero();
  Body b = ball(0.01, 0.01, 0.0);
  b.X_WB.translation() = Eigen::Vector3d(0.0, 0.0, -0.011);
  model.bodies.push_back(b);
  Tissue spring;
  spring.name = "stiff";
  spring.origin = {-1, Eigen::Vector3d::Zero()};
  spring.insertion = {0, Eigen::Vector3d::Zero()};
  spring.stiffness_N_per_m = 1e9;  // omega h = 316 at 1 ms: explicit integration explodes
  spring.slack_length_m = 0.01;
  spring.overstretch_limit = 0;
  model.tissues.push_back(spring);
  World w(model);
  try {
    run_for(w, 1.0);
    FAIL() << "diverging run finished";
  } catch (const ProcessError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("at t = "), std::string::npos) << msg;
    EXPECT_TRUE(msg.find("'ball'") != std::string::npos || msg.find("'stiff'") != std::string::npos) << msg;
  }
}

TEST(World, overstretched_tissue_stops_the_run) {
  Model model;
  model.gravity_W.setZero();
  model.bodies.push_back(ball(0.01, 0.1, -0.02));
  Tissue lig;
  lig.name = "mcl";
  lig.origin = {-1, Eigen::Vector3d::Zero()};
  lig.insertion = {0, Eigen::Vector3d::Zero()};
  lig.stiffness_N_per_m = 1;
  lig.slack_length_m = 0.02;
  lig.overstretch_limit = 2;
  model.tissues.push_back(lig);
  Load pull;
  pull.force_N = Eigen::Vector3d(0, 0, -10);
  model.loads.push_back(pull);
  World w(model);
  try {
    run_for(w, 1.0);
    FAIL() << "overstretch not caught";
  } catch (const ProcessError& e) {
    EXPECT_NE(std::string(e.what()).find("tissue 'mcl' is stretched"), std::string::npos) << e.what();
  }
}

TEST(World, non_physical_models_are_input_errors_naming_the_key) {
  auto expect_error = [](Model m, const std::string& key) {
    try {
      World w(m);
      ADD_FAILURE() << "accepted: " << key;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  Model base;
  base.bodies.push_back(ground());
  base.bodies.push_back(ball(0.01, 1.0, 0.5));
  Model m = base;
  m.bodies[1].mass_kg = -2;
  expect_error(m, "mass_kg = -2");
  m = base;
  m.bodies[1].material.restitution = 1.5;
  expect_error(m, "restitution = 1.5");
  m = base;
  m.solver.time_step_s = 0;
  expect_error(m, "time_step_s = 0");
  m = base;
  m.bodies[1].shape.kind = ShapeKind::mesh;
  m.bodies[1].shape.mesh = test::box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones() * 0.01);
  expect_error(m, "concave mesh");
  m = base;
  m.bodies[1].I_com_B = Eigen::Vector3d(1, 1, 5).asDiagonal();
  expect_error(m, "I1 + I2 >= I3");
  m = base;
  m.bodies[1].X_WB.translation().x() = std::nan("");
  expect_error(m, "position_m");
  m = base;
  Load l;
  l.body = 0;
  m.loads.push_back(l);
  expect_error(m, "is fixed");
  m = base;
  Tissue t;
  t.name = "t";
  t.insertion.body = 7;
  m.tissues.push_back(t);
  expect_error(m, "insertion.body = 7");
  m = base;
  t.insertion.body = 1;
  t.activation.points = {{0, 0.5}};
  m.tissues.push_back(t);
  expect_error(m, "a ligament is passive");
  m = base;
  t.activation.points.clear();
  t.nodes = 12;
  t.node_mass_kg = 0.001;
  t.stiffness_N_per_m = 40;
  t.damping_Ns_per_m = 0.1;
  m.tissues.push_back(t);
  expect_error(m, "too light for its springs");
  m = base;
  m.bodies[1].material.contact_stiffness_N_per_m = 1e4;
  expect_error(m, "needs solver split_impulse off");
}

// A flat torus (moving, concave) dropped over a thin fixed peg: a shape that keeps the hole
// falls around the peg onto the ground; one that fills the hole sits on the peg.
double torus_rest_height(Shape shape, Progress& progress) {
  const TriMesh torus = test::torus(0.04, 0.012, 48, 16);
  Model model;
  model.bodies.push_back(ground());
  Body peg;
  peg.name = "peg";
  peg.fixed = true;
  peg.shape.kind = ShapeKind::cylinder;
  peg.shape.radius_m = 0.008;
  peg.shape.half_extents_m = Eigen::Vector3d(0, 0, 0.05);
  peg.X_WB.translation() = Eigen::Vector3d(0, 0, 0.05);
  model.bodies.push_back(peg);
  if (shape.kind == ShapeKind::convex_decomposition) shape.mesh = torus;
  Body t = body_from_mesh("torus", torus, 1000, shape);
  t.X_WB.translation() = Eigen::Vector3d(0.002, 0, 0.13);
  t.material.friction = 0.2;
  model.bodies.push_back(t);
  RunOptions run;
  run.duration_s = 1.5;
  run.record_every = 100;
  const Recording rec = simulate(model, run, progress);
  return rec.frames.back().bodies[2].X_WB.translation().z();
}

TEST(World, concave_moving_body_keeps_its_hole_as_sphere_shell_and_as_convex_decomposition) {
  Progress progress;
  const TriMesh torus = test::torus(0.04, 0.012, 48, 16);
  const double shell = torus_rest_height(sphere_shell(torus, 0.0015, 0.003), progress);
  Shape hacd;
  hacd.kind = ShapeKind::convex_decomposition;
  hacd.clusters = 12;
  hacd.concavity_m = 0.001;
  const double hulls = torus_rest_height(hacd, progress);
  // Resting on the ground: the tube radius (plus the shell's sphere radius for the shell).
  EXPECT_NEAR(shell, 0.012 + 0.0015, 0.002);
  EXPECT_NEAR(hulls, 0.012, 0.002);
  EXPECT_TRUE(progress.warnings().empty());
}

// A torus's sphere shell dropped from `drop_m` onto a fixed mesh slab (a body of kind mesh, the
// humerus's kind) and comes to rest: its height, and the lowest it went on the way.
struct Landing {
  double rest_m, lowest_m;
};
Landing shell_on_mesh_slab(bool cull, double drop_m) {
  Model model;
  Body slab;
  slab.name = "slab";
  slab.fixed = true;
  slab.shape.kind = ShapeKind::mesh;
  slab.shape.mesh = test::box(Eigen::Vector3d(-0.1, -0.1, -0.02), Eigen::Vector3d(0.1, 0.1, 0));
  slab.material.friction = 0.5;
  model.bodies.push_back(slab);
  const TriMesh torus = test::torus(0.04, 0.012, 48, 16);
  Body t = body_from_mesh("torus", torus, 1000, sphere_shell(torus, 0.0015, 0.003));
  t.X_WB.translation() = Eigen::Vector3d(0.003, -0.002, drop_m);
  t.X_WB.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix();
  t.material.friction = 0.5;
  model.bodies.push_back(t);
  model.solver.cull_shell_spheres = cull;
  World w(model);
  Landing out{0, 1e9};
  for (int i = 0; i < 1500; ++i) {
    w.step();
    out.lowest_m = std::min(out.lowest_m, w.state().bodies[1].X_WB.translation().z());
  }
  out.rest_m = w.state().bodies[1].X_WB.translation().z();
  return out;
}

TEST(World, a_sphere_shell_meets_a_fixed_mesh_as_bullets_own_walk_over_all_its_spheres_does) {
  // Lying flat on the slab the torus's centre is a tube radius plus a sphere radius up, less
  // the shell's inset (its spheres sit on the surface); tilted by the fall it rests the same way.
  for (const double drop : {0.03, 0.5}) {  // at 0.5 m it meets the slab at 3 m/s, 3 mm a step
    const Landing culled = shell_on_mesh_slab(true, drop), walked = shell_on_mesh_slab(false, drop);
    SCOPED_TRACE(drop);
    EXPECT_NEAR(culled.rest_m, walked.rest_m, 2e-5);
    EXPECT_NEAR(culled.rest_m, 0.012 + 0.0015, 0.001);
    EXPECT_GT(culled.lowest_m, 0.012 - 0.002);  // no sphere went through
  }
}

// A chain stretched over a moving ball (its body frame off its centre and turned, its shell 2 mm
// spheres on every vertex; heavy enough not to move under the chain's pull): the ball's own
// signed distance at the chain's node nearest it, with and without a field for nodes to meet.
double node_rest_above_ball(bool field) {
  const double R = 0.02, shell = 0.002;
  TriMesh mesh_B = test::sphere(R, 3);
  mesh_B.V.col(0).array() += 0.01;
  Model model;
  model.gravity_W = Eigen::Vector3d::Zero();
  Body ball = body_from_mesh("ball", mesh_B, 1e11, sphere_shell(mesh_B, shell, 0));
  ball.X_WB = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(-0.01, 0, 0);
  auto distance = std::make_shared<const mesh::SignedDistance>(mesh_B);
  if (field) ball.node_surface = std::make_shared<const DistanceField>(distance, 0.0005, 0.01);
  const Eigen::Vector3d centre_W = ball.X_WB * Eigen::Vector3d(0.01, 0, 0);
  model.bodies.push_back(ball);
  model.tissues.push_back(band(Attachment{-1, centre_W + Eigen::Vector3d(-0.05, 0.01, 0)}, Attachment{-1, centre_W + Eigen::Vector3d(0.05, 0.01, 0)},
                               centre_W + Eigen::Vector3d(0, 0.04, 0), 5));
  World w(model);
  run_for(w, 2.0);
  const Eigen::Isometry3d X_BW = w.state().bodies[0].X_WB.inverse();
  double nearest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : w.state().tissues[0].p_W_nodes) nearest = std::min(nearest, (*distance)(X_BW * p));
  return nearest;
}

TEST(World, tissue_nodes_meet_a_bodys_node_surface_instead_of_its_shell) {
  const double r = Tissue{}.node_radius_m;
  // On the field a node rests its radius above the surface (the field's B-spline is within
  // microns of the faceted ball at 0.5 mm); on the shell a sphere radius further out, or less
  // where it sinks between the spheres.
  EXPECT_NEAR(node_rest_above_ball(true), r, 2e-5);
  EXPECT_GT(node_rest_above_ball(false), r + 0.001);
}

// A slack muscle on its tone between two points 0.1 m apart, its nodes weighted (20 g): how
// unevenly its segments end up spaced, and its tension, under either chain law.
struct HangingChain {
  double spread_m, tension_N;
};
HangingChain hanging_chain(bool whole_length) {
  Model model;
  model.gravity_W = Eigen::Vector3d(0, 0, -9.81);
  Tissue t;
  t.name = "muscle";
  t.kind = TissueKind::muscle;
  t.origin = {-1, Eigen::Vector3d(-0.05, 0, 0)};
  t.insertion = {-1, Eigen::Vector3d(0.05, 0, 0)};
  t.nodes = 4;
  t.node_mass_kg = 0.02;
  t.node_damping = 0.9;
  t.stiffness_N_per_m = 100;
  t.slack_length_m = 0.12;
  t.damping_Ns_per_m = 0.5;
  t.max_isometric_force_N = 100;
  t.activation.points = {{0.0, 0.02}};  // 2 N of tone
  t.whole_length = whole_length;
  t.chain_spacing_N_per_m = 100;
  t.chain_regularisation_N_per_m = 0.1;
  model.tissues.push_back(t);
  World w(model);
  run_for(w, 3.0);
  const TissueState& ts = w.state().tissues[0];
  std::vector<Eigen::Vector3d> p{t.origin.p_B};
  p.insert(p.end(), ts.p_W_nodes.begin(), ts.p_W_nodes.end());
  p.push_back(t.insertion.p_B);
  double shortest = 1, longest = 0;
  for (std::size_t k = 1; k < p.size(); ++k) {
    shortest = std::min(shortest, (p[k] - p[k - 1]).norm());
    longest = std::max(longest, (p[k] - p[k - 1]).norm());
  }
  return {longest - shortest, ts.tension_N};
}

TEST(World, a_whole_length_chain_keeps_its_nodes_evenly_spaced_and_pulls_with_its_tone) {
  // Each segment of the thesis' chain is a spring of a fifth of the slack length: a slack chain's
  // weighted nodes slide towards the middle until the outer segments reach that length, 24 mm,
  // and hold them (19 mm between the longest and shortest segment on 2026-12-24). The
  // whole-length law keeps them spaced to within their weight over the spacing spring (0.4 mm)
  // and pulls with its tone, 2 N, plus the regularisation's k_r l (2 mN).
  const HangingChain segments = hanging_chain(false), whole = hanging_chain(true);
  EXPECT_GT(segments.spread_m, 0.01);
  EXPECT_LT(whole.spread_m, 0.002);
  EXPECT_NEAR(whole.tension_N, 2.0, 0.005);
}

}  // namespace
}  // namespace arthro::sim
