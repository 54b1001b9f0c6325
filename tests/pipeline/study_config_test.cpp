#include "pipeline/study_config.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "pipeline/implant_config.h"

namespace arthro::pipeline {
namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StudyConfig, reads_bounds_free_parameters_and_the_optimiser) {
  const StudyConfig c = parse_study_config(
      "joint: j.yaml\nimplant:\n  free: [axis_offset_y_mm]\n  bounds: {axis_offset_y_mm: [-1, 2]}\noptimize:\n  algorithm: crs2\n  polish: none\n",
      "s.yaml", "/base");
  EXPECT_EQ(c.joint, std::filesystem::path("/base/j.yaml"));
  ASSERT_EQ(c.objective.free.size(), 1u);
  EXPECT_EQ(c.objective.bounds.at("axis_offset_y_mm"), std::make_pair(-1.0, 2.0));
  EXPECT_EQ(c.optimizer.algorithm, "crs2");
  EXPECT_EQ(c.optimizer.polish, "none");
}

TEST(StudyConfig, model_defaults_to_equilibrium_and_is_checked) {
  EXPECT_EQ(parse_study_config("joint: j.yaml\n", "s.yaml", "/").model, sim::JointModel::equilibrium);
  EXPECT_EQ(parse_study_config("joint: j.yaml\nmodel: dynamic\n", "s.yaml", "/").model, sim::JointModel::dynamic);
  const std::string bad = message_of([] { parse_study_config("joint: j.yaml\nmodel: kinematic\n", "s.yaml", "/"); });
  EXPECT_NE(bad.find("s.yaml:line 2"), std::string::npos) << bad;
  EXPECT_NE(bad.find("kinematic"), std::string::npos) << bad;
}

// Regression (fuzz_study, first CI run): a key that is itself a mapping ("? key: value") made
// yaml-cpp throw out of the reader's unknown-key check, and the CLI would have aborted.
TEST(StudyConfig, a_key_that_is_a_mapping_is_an_input_error_naming_the_line) {
  const std::string text = "joint: j.yaml\noptimize:\n?  initial_step: /7\n";
  EXPECT_NE(message_of([&] { parse_study_config(text, "s.yaml", "/"); }).find("s.yaml:line 3"), std::string::npos);
  EXPECT_NE(message_of([&] { parse_implant_parameters("family: distal_humerus\n? [a, b]: 1\n", "p.yaml"); }).find("p.yaml:line 2"),
            std::string::npos);
}

TEST(StudyConfig, bounds_outside_the_family_or_reversed_are_refused) {
  EXPECT_NE(message_of([] { parse_study_config("joint: j.yaml\nimplant:\n  bounds: {thickness_mm: [3, 2]}\n", "s.yaml", "/"); })
                .find("implant.bounds.thickness_mm"),
            std::string::npos);
  EXPECT_NE(message_of([] { parse_study_config("joint: j.yaml\nimplant:\n  bounds: {thickness_mm: [0.5, 2]}\n", "s.yaml", "/"); })
                .find("outside"),
            std::string::npos);
}

TEST(StudyConfig, polynomial_chaos_needs_more_runs_than_terms) {
  // Two free parameters of degree 3: C(5, 3) = 10 terms.
  const std::string head = "joint: j.yaml\nimplant:\n  free: [axis_offset_y_mm, axis_offset_z_mm]\nsensitivity:\n  method: pce\n  degree: 3\n";
  const StudyConfig c = parse_study_config(head + "  samples: 25\n", "s.yaml", "/");
  EXPECT_EQ(c.sensitivity.method, optimize::SensitivityMethod::pce);
  EXPECT_EQ(c.sensitivity.degree, 3);
  const std::string few = message_of([&] { parse_study_config(head + "  samples: 10\n", "s.yaml", "/"); });
  EXPECT_NE(few.find("s.yaml:line 7"), std::string::npos) << few;
  EXPECT_NE(few.find("sensitivity.samples"), std::string::npos) << few;
  EXPECT_NE(few.find("10 terms"), std::string::npos) << few;
  const std::string zero = message_of([] {
    parse_study_config("joint: j.yaml\nsensitivity:\n  method: pce\n  samples: 500\n  degree: 0\n", "s.yaml", "/");
  });
  EXPECT_NE(zero.find("sensitivity.degree"), std::string::npos) << zero;
  EXPECT_NE(zero.find("line 5"), std::string::npos) << zero;
}

}  // namespace
}  // namespace arthro::pipeline
