// sim/ used from several threads at once, as `arthro sweep`, `sensitivity` and `optimize
// --jobs` use it: every thread builds its own joints, Bullet worlds and equilibrium energies.
// Built twice: into sim_tests, and with ThreadSanitizer over sim/'s sources into tsan_tests
// (ARTHRO_TSAN_TESTS, run by .ci/run), which reports any data race between the threads.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "common/progress.h"
#include "mesh/shapes.h"
#include "sim/distance_field.h"
#include "sim/joint.h"
#include "sim/protocol.h"
#include "sim/validation.h"

namespace arthro::sim {
namespace {

struct Case {
  std::string scene;
  std::map<std::string, std::vector<double>> set;
};

// Small cases of the engine's scenes (each builds and steps Bullet worlds) and of the
// equilibrium model's (each builds a joint and solves its energy).
std::vector<Case> cases() {
  return {{"wrap-sphere", {{"segments", {5}}, {"settle_s", {0.3}}}},
          {"restitution", {{"restitution", {0.5}}, {"bounces", {2}}, {"drop_height_mm", {100}}}},
          {"ligament-curve", {{"loads_N", {2, 20}}}},
          {"torsion-pendulum", {{"target_deg", {30, 90}}}}};
}

std::vector<double> values(const SceneResult& r) {
  std::vector<double> v;
  for (const Metric& m : r.metrics) v.push_back(m.value);
  return v;
}

TEST(Threads, scenes_run_side_by_side_give_what_they_give_alone) {
  const std::vector<Case> list = cases();
  std::vector<std::vector<double>> alone;
  for (const Case& c : list) {
    Progress progress;
    alone.push_back(values(run_scene(c.scene, c.set, progress)));
  }
  // Two of each case at once, all started together.
  std::vector<std::vector<double>> together(2 * list.size());
  std::vector<std::string> errors(2 * list.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < together.size(); ++i)
    threads.emplace_back([&, i] {
      try {
        Progress progress;
        together[i] = values(run_scene(list[i % list.size()].scene, list[i % list.size()].set, progress));
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    });
  for (std::thread& t : threads) t.join();
  for (std::size_t i = 0; i < together.size(); ++i) {
    EXPECT_EQ(errors[i], "") << list[i % list.size()].scene;
    EXPECT_EQ(together[i], alone[i % list.size()]) << list[i % list.size()].scene;
  }
}

// One hinge joint run by several threads at once gives what it gives alone.
void hinge_on_several_threads(DynamicContact contact) {
  JointSpec spec;
  spec.name = "hinge";
  spec.dynamic.contact = contact;
  if (contact == DynamicContact::elastic_foundation) {
    spec.dynamic.contact_damping_s = 2e-4;
    spec.dynamic.solver.time_step_s = 2.5e-4;
  }
  spec.gravity_W = {0, -9.81, 0};
  spec.settle.duration_s = 0.05;
  BoneSpec groove;
  groove.name = "groove";
  groove.mesh = std::make_shared<const TriMesh>(mesh::trough(0.0105, 0.025, 64, 7));
  groove.fixed = true;
  groove.contact_faces = 0;
  groove.cartilage_m = 0.00025;
  groove.landmarks_B = {{"medial_epicondyle", {0, 0, -0.02}}, {"lateral_epicondyle", {0, 0, 0.02}}, {"head_centre", {0, 0.3, 0}}};
  BoneSpec spool;
  spool.name = "spool";
  spool.mesh = std::make_shared<const TriMesh>(mesh::cylinder(0.010, 0.020, 64, 5));
  spool.contact_faces = 0;
  spool.cartilage_m = 0.00025;
  spool.mass_kg = 2.0;
  spool.landmarks_B = {{"ulnar_styloid", {0, -0.25, 0}}, {"radial_styloid", {0, -0.25, 0.02}}};
  spec.anatomy.bones = {groove, spool};
  spec.anatomy.roles.proximal = "groove";
  spec.anatomy.roles.distal = "spool";
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  ASSERT_EQ(joint.model.force_fields.size(), contact == DynamicContact::elastic_foundation ? 1u : 0u);
  auto last_pose = [&] {
    Progress quiet;
    const std::vector<sim::Run> runs = run_protocol(joint, Protocol::settle, quiet);
    return runs.back().recording.frames.back().bodies[1].X_WB.matrix();
  };
  const Eigen::Matrix4d alone = last_pose();
  std::vector<Eigen::Matrix4d> together(4);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < together.size(); ++i) threads.emplace_back([&, i] { together[i] = last_pose(); });
  for (std::thread& t : threads) t.join();
  for (const Eigen::Matrix4d& m : together) EXPECT_EQ(m, alone);
}

// Through the elastic foundation (a force field with lazily filled distance bricks): each world
// steps its own clone of the force field, and the clones share the distance fields and their
// bricks.
TEST(Threads, one_elastic_foundation_joint_run_on_several_threads_gives_what_it_gives_alone) {
  hinge_on_several_threads(DynamicContact::elastic_foundation);
}

// Through the spool's sphere shell against the fixed groove (each world's shell contact keeps
// its own distance tree of the groove and its spheres' state; Bullet's contact threshold is a
// global).
TEST(Threads, one_shell_contact_joint_run_on_several_threads_gives_what_it_gives_alone) {
  hinge_on_several_threads(DynamicContact::shell);
}

// One distance field filled by several threads at once, each walking the same points from
// another start (so they race for the same bricks): every value is the one a field of its own
// gives, and each brick is kept once.
TEST(Threads, one_distance_field_filled_by_several_threads_gives_what_it_gives_alone) {
  const auto surface = std::make_shared<const mesh::SignedDistance>(mesh::sphere(0.01, 4));
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 400; ++i) {
    const double t = 0.1 * i, z = std::cos(0.37 * i);
    points.push_back((0.01 + 0.003 * std::sin(1.3 * i)) * Eigen::Vector3d(std::sqrt(1 - z * z) * std::cos(t), std::sqrt(1 - z * z) * std::sin(t), z));
  }
  const DistanceField own(surface, 0.0005, 0.004);
  std::vector<double> alone;
  for (const Eigen::Vector3d& p : points) alone.push_back(own.at(p).value);
  const DistanceField shared(surface, 0.0005, 0.004);
  std::vector<std::vector<double>> together(4, std::vector<double>(points.size()));
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < together.size(); ++k)
    threads.emplace_back([&, k] {
      for (std::size_t n = 0; n < points.size(); ++n) {
        const std::size_t i = (n + k * points.size() / together.size()) % points.size();
        together[k][i] = shared.at(points[i]).value;
      }
    });
  for (std::thread& t : threads) t.join();
  for (const std::vector<double>& values : together) EXPECT_EQ(values, alone);
  EXPECT_EQ(shared.bricks_computed(), own.bricks_computed());
}

}  // namespace
}  // namespace arthro::sim
