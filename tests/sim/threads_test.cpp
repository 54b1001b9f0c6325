// sim/ used from several threads at once, as `arthro sweep`, `sensitivity` and `optimize
// --jobs` use it: every thread builds its own joints, Bullet worlds and equilibrium energies.
// Built twice: into sim_tests, and with ThreadSanitizer over sim/'s sources into tsan_tests
// (ARTHRO_TSAN_TESTS, run by .ci/run), which reports any data race between the threads.
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <thread>
#include <vector>

#include "common/progress.h"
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

}  // namespace
}  // namespace arthro::sim
