// `arthro implant fit`, `arthro optimize recover`, `arthro sensitivity` (with shards and merge)
// on the sample elbow, at budgets small enough for CI: exit codes, reports, resume, shard/merge
// equality and config errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/cli_test.h"

namespace arthro::test {
namespace {

std::string sample_joint() { return sample_file("joint.yaml"); }

// A study on the sample joint with a tiny local-sensitivity design (one factor: 3 points).
fs::path write_study(const TempDir& dir, const std::string& extra = "") {
  const fs::path p = dir / "study.yaml";
  write_text(p, "joint: " + sample_joint() +
                    "\nimplant:\n  start: defaults\n  free: [axis_offset_y_mm]\noptimize:\n  max_evaluations: 3\n"
                    "sensitivity:\n  method: local\n  step_fraction: 0.1\n" + extra);
  return p;
}

TEST(OptimizeCli, recover_takes_the_configs_joint_relative_to_the_config_and_needs_one) {
  TempDir dir;
  ASSERT_EQ(run_command(std::string(ARTHRO_BINARY) + " implant defaults --family distal_humerus > " + (dir / "truth.yaml").string()).code, 0);
  const std::string truth = " --truth " + (dir / "truth.yaml").string() + " --out " + (dir / "out").string();
  // Neither --joint nor --config: nothing says which joint.
  const Result none = arthro("optimize recover" + truth);
  EXPECT_EQ(none.code, 2) << none.out;
  EXPECT_NE(none.out.find("--joint"), std::string::npos) << none.out;
  // A config whose joint key names a file beside it, not in the working directory.
  fs::create_directories(dir / "study");
  write_text(dir / "study" / "study.yaml", "joint: missing_joint.yaml\nimplant:\n  start: defaults\n");
  const Result missing = arthro("optimize recover" + truth + " --config " + (dir / "study" / "study.yaml").string());
  EXPECT_EQ(missing.code, 2) << missing.out;
  EXPECT_NE(missing.out.find((dir / "study" / "missing_joint.yaml").string()), std::string::npos) << missing.out;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// A start outside the study's bounds (the sample's fitted sulcus is, against its own study) is
// moved into the box, and the report says so.
TEST(OptimizeCli, a_start_outside_the_bounds_is_moved_to_the_bound_with_a_warning) {
  TempDir dir;
  write_text(dir / "study.yaml", "joint: " + sample_joint() +
                                     "\nimplant:\n  start: defaults\n  free: [axis_offset_y_mm]\n  bounds: {axis_offset_y_mm: [0.5, 2]}\n"
                                     "optimize:\n  max_evaluations: 1\n");
  const Result r = arthro("optimize " + (dir / "study.yaml").string() + " --out " + (dir / "out").string() + " --json " + (dir / "r.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto warnings = read_json(dir / "r.json")["warnings"];
  bool said = false;
  for (const auto& w : warnings) said = said || w.get<std::string>().find("start: axis_offset_y_mm = 0 is outside the bounds [0.5, 2]: the optimiser starts at 0.5") != std::string::npos;
  EXPECT_TRUE(said) << warnings.dump();
  // Its one evaluation installed the implant on the part of the humerus near it.
  const auto installation = read_json(dir / "r.json")["installation"];
  EXPECT_EQ(installation["region"].get<std::string>().rfind("split: ", 0), 0u) << installation.dump();
  EXPECT_EQ(installation["installs_in_region"].get<int>(), 1) << installation.dump();
  EXPECT_EQ(installation["installs_on_whole_bone"].get<int>(), 0) << installation.dump();
}

TEST(ImplantFitCli, fits_the_sample_humerus_and_writes_a_parameter_file_make_reads) {
  TempDir dir;
  const Result r = arthro("implant fit " + sample_joint() + " --out " + (dir / "fit.yaml").string() + " --json " + (dir / "fit.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = read_json(dir / "fit.json");
  EXPECT_LT(j["rms_mm"].get<double>(), 2.0);
  EXPECT_GT(j["points_used"].get<int>(), 1000);
  EXPECT_EQ(arthro("implant make " + (dir / "fit.yaml").string() + " --out " + (dir / "fit.stl").string()).code, 0);
}

TEST(OptimizeCli, recover_reports_truth_recovered_and_error_and_resumes_from_its_history) {
  TempDir dir;
  ASSERT_EQ(run_command(std::string(ARTHRO_BINARY) + " implant defaults --family distal_humerus > " + (dir / "truth.yaml").string()).code, 0);
  std::string truth = read_bytes(dir / "truth.yaml");
  const std::string key = "axis_offset_y_mm: {value: 0,";
  ASSERT_NE(truth.find(key), std::string::npos);
  truth.replace(truth.find(key), key.size(), "axis_offset_y_mm: {value: 0.8,");
  write_text(dir / "truth.yaml", truth);
  const std::string cmd = "optimize recover --truth " + (dir / "truth.yaml").string() + " --joint " + sample_joint() + " --out " + (dir / "out").string() +
                          " --max-evaluations 3 --free axis_offset_y_mm --json " + (dir / "r.json").string();
  const Result r = arthro(cmd);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = read_json(dir / "r.json");
  ASSERT_EQ(j["parameters"].size(), 1u);
  const auto& p = j["parameters"][0];
  EXPECT_EQ(p["name"], "axis_offset_y_mm");
  EXPECT_EQ(p["truth"].get<double>(), 0.8);
  EXPECT_NEAR(p["error"].get<double>(), p["recovered"].get<double>() - 0.8, 1e-6);
  EXPECT_EQ(j["evaluations"].get<int>(), 3);
  EXPECT_TRUE(j["cor_rms_mm"].is_number());
  const std::string recovered = read_bytes(dir / "out" / "recovered.yaml");
  const std::string history = read_bytes(dir / "out" / "history.csv");
  // A second run replays the history instead of simulating again and ends in the same place.
  const Result again = arthro(cmd);
  ASSERT_EQ(again.code, 0) << again.out;
  EXPECT_EQ(read_json(dir / "r.json")["cached_evaluations"].get<int>(), 3);
  EXPECT_EQ(read_bytes(dir / "out" / "recovered.yaml"), recovered);
  // kill -9 part-way through a fresh run (wherever it lands): its history holds only whole
  // rows of the uninterrupted one, and the resumed run ends with the same history and result.
  std::string cut = cmd;
  cut.replace(cut.find((dir / "out").string()), (dir / "out").string().size(), (dir / "cut").string());
  // (Killed once the first evaluation is logged, below the hash and header lines.)
  const auto killed = run_killed_when(std::string(ARTHRO_BINARY) + " " + cut + " -q", has_lines((dir / "cut" / "history.csv").string(), 3));
  EXPECT_NE(killed.code, 0);
  if (fs::exists(dir / "cut" / "history.csv")) {
    const std::string partial = read_bytes(dir / "cut" / "history.csv");
    EXPECT_EQ(history.compare(0, partial.size(), partial), 0) << partial;
  }
  const Result resumed = arthro(cut);
  ASSERT_EQ(resumed.code, 0) << resumed.out;
  EXPECT_EQ(read_bytes(dir / "cut" / "history.csv"), history);
  EXPECT_EQ(read_bytes(dir / "cut" / "recovered.yaml"), recovered);
  for (const auto& entry : fs::directory_iterator(dir / "cut"))
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
}

// Least squares on the residuals recovers a two-parameter truth from the defaults in a budget a
// BOBYQA run needs many times over, and reports its Jacobian (the full six-parameter recovery is
// bench/recover.sh).
TEST(OptimizeCli, levenberg_marquardt_recovers_the_axis_position_and_reports_its_jacobian) {
  TempDir dir;
  ASSERT_EQ(run_command(std::string(ARTHRO_BINARY) + " implant defaults --family distal_humerus > " + (dir / "truth.yaml").string()).code, 0);
  std::string truth = read_bytes(dir / "truth.yaml");
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"axis_offset_y_mm: {value: 0,", "axis_offset_y_mm: {value: 0.8,"},
                                   {"axis_offset_z_mm: {value: 0,", "axis_offset_z_mm: {value: -0.6,"}}) {
    ASSERT_NE(truth.find(key), std::string::npos);
    truth.replace(truth.find(key), key.size(), value);
  }
  write_text(dir / "truth.yaml", truth);
  write_text(dir / "study.yaml", "joint: " + sample_joint() +
                                     "\nimplant:\n  start: defaults\n  bounds: {axis_offset_y_mm: [-2, 2], axis_offset_z_mm: [-2, 2]}\n"
                                     "optimize:\n  algorithm: levenberg_marquardt\n  x_tolerance: 0.002\n");
  const Result r = arthro("optimize recover --truth " + (dir / "truth.yaml").string() + " --config " + (dir / "study.yaml").string() + " --out " +
                          (dir / "out").string() + " --max-evaluations 16 --free axis_offset_y_mm axis_offset_z_mm --json " + (dir / "r.json").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = read_json(dir / "r.json");
  for (const auto& p : j["parameters"]) EXPECT_LT(std::abs(p["error"].get<double>()), 0.05) << p.dump();
  EXPECT_LT(j["cor_rms_mm"].get<double>(), 0.02);
  EXPECT_LE(j["evaluations"].get<int>(), 16);
  const auto& values = j["identifiability"]["jacobian_singular_values_per_range"];
  ASSERT_EQ(values.size(), 2u);
  EXPECT_GT(values[1].get<double>(), 0.1);  // both offsets move the COR path
  EXPECT_EQ(j["identifiability"]["weakest_direction_fraction_of_range"].size(), 2u);
}

TEST(SensitivityCli, shards_merged_equal_the_single_run) {
  TempDir dir;
  const fs::path study = write_study(dir);
  ASSERT_EQ(arthro("sensitivity " + study.string() + " --out " + (dir / "all").string()).code, 0);
  for (const char* s : {"1/2", "2/2"}) {
    const std::string name = std::string("s") + s[0];
    const Result r = arthro("sensitivity " + study.string() + " --out " + (dir / name).string() + " --shard " + s);
    ASSERT_EQ(r.code, 0) << r.out;
  }
  const Result m = arthro("sensitivity merge " + study.string() + " " + (dir / "s1").string() + " " + (dir / "s2").string() + " --out " + (dir / "m").string());
  ASSERT_EQ(m.code, 0) << m.out;
  const std::string single = read_bytes(dir / "all" / "sensitivity.csv");
  EXPECT_EQ(read_bytes(dir / "m" / "sensitivity.csv"), single);
  EXPECT_NE(single.find("cor_rms_mm,axis_offset_y_mm,"), std::string::npos) << single;
  // A merge missing a shard says how many points are missing.
  const Result partial = arthro("sensitivity merge " + study.string() + " " + (dir / "s1").string() + " --out " + (dir / "p").string());
  EXPECT_EQ(partial.code, 2);
  EXPECT_NE(partial.out.find("points are in none of the 1 shard files"), std::string::npos) << partial.out;
  EXPECT_FALSE(fs::exists(dir / "p"));
}

TEST(SensitivityCli, killed_mid_study_leaves_only_complete_points_and_resumes_to_the_same_result) {
  TempDir dir;
  const fs::path study = dir / "study.yaml";
  write_text(study, "joint: " + sample_joint() +
                        "\nimplant:\n  start: defaults\nsensitivity:\n  method: local\n  step_fraction: 0.1\n"
                        "  factors: [axis_offset_y_mm, capitellum_sagittal_radius_mm]\n");
  const std::string args = " sensitivity " + study.string() + " --jobs 1 -q --out ";
  ASSERT_EQ(arthro(args + (dir / "whole").string()).code, 0);
  // kill -9 part-way through: as soon as the first point is complete; the checks hold wherever
  // it lands.
  const auto killed = run_killed_when(std::string(ARTHRO_BINARY) + args + (dir / "cut").string(),
                                      "ls " + (dir / "cut" / "points").string() + " 2>/dev/null | grep -v '[.]tmp[.]' | grep -q .");
  EXPECT_NE(killed.code, 0);
  EXPECT_FALSE(fs::exists(dir / "cut" / "sensitivity.csv"));  // written only at the end
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir / "cut" / "points", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".tmp.") != std::string::npos) continue;  // a killed write; removed on resume
    EXPECT_EQ(read_bytes(entry.path()), read_bytes(dir / "whole" / "points" / name)) << name;
  }
  const Result resumed = arthro(args + (dir / "cut").string());
  ASSERT_EQ(resumed.code, 0) << resumed.out;
  EXPECT_EQ(read_bytes(dir / "cut" / "sensitivity.csv"), read_bytes(dir / "whole" / "sensitivity.csv"));
  EXPECT_EQ(read_bytes(dir / "cut" / "shard_1_of_1.csv"), read_bytes(dir / "whole" / "shard_1_of_1.csv"));
  for (const auto& entry : fs::directory_iterator(dir / "cut" / "points"))
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
}

// The polynomial chaos method end to end on the sample: one factor, degree 2 (3 terms), 4 points.
TEST(SensitivityCli, polynomial_chaos_writes_indices_and_the_surrogates_accuracy) {
  TempDir dir;
  const fs::path study = dir / "study.yaml";
  write_text(study, "joint: " + sample_joint() +
                        "\nimplant:\n  start: defaults\n  free: [axis_offset_y_mm]\n  bounds: {axis_offset_y_mm: [-1, 1]}\n"
                        "sensitivity:\n  method: pce\n  degree: 2\n  samples: 4\n  bootstrap: 20\n");
  const Result r = arthro("sensitivity " + study.string() + " --jobs 2 -q --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto a = read_json(dir / "out" / "sensitivity.json")["analysis"];
  EXPECT_EQ(a["method"], "pce");
  EXPECT_EQ(a["surrogate"]["terms"], 3);
  EXPECT_EQ(a["surrogate"]["degree"], 2);
  ASSERT_TRUE(a["surrogate"]["outputs"].contains("cor_rms_mm")) << a.dump();
  EXPECT_TRUE(a["surrogate"]["outputs"]["cor_rms_mm"].contains("loo_q2"));
  // One factor holds all of every output's variance.
  for (const auto& e : a["effects"]) {
    if (e["total"].is_null()) continue;  // an output that did not vary
    EXPECT_NEAR(e["first"].get<double>(), 1.0, 1e-9) << e.dump();
    EXPECT_NEAR(e["total"].get<double>(), 1.0, 1e-9) << e.dump();
  }
  const std::string csv = read_bytes(dir / "out" / "sensitivity.csv");
  EXPECT_EQ(csv.rfind("output,factor,first,first_low,first_high,total,total_low,total_high\n", 0), 0u) << csv;
  EXPECT_TRUE(fs::exists(dir / "out" / "sensitivity_cor_rms_mm.svg"));
}

TEST(StudyConfigCli, unknown_key_wrong_value_and_unknown_parameter_exit_2_naming_file_and_line) {
  TempDir dir;
  const fs::path p = dir / "bad.yaml";
  write_text(p, "joint: " + sample_joint() + "\noptimize:\n  max_evaluation: 3\n");
  Result r = arthro("optimize " + p.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("bad.yaml:line 3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max_evaluations"), std::string::npos) << r.out;  // the suggestion
  write_text(p, "joint: " + sample_joint() + "\noptimize:\n  algorithm: bfgs\n");
  r = arthro("optimize " + p.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("line 3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bobyqa"), std::string::npos) << r.out;
  write_text(p, "joint: " + sample_joint() + "\nimplant:\n  free: [axis_offset_w_mm]\n");
  r = arthro("optimize " + p.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("'axis_offset_w_mm' is not a parameter of distal_humerus"), std::string::npos) << r.out;
  write_text(p, "joint: " + sample_joint() + "\nimplant:\n  bounds: {thickness_mm: [2, 9]}\n");
  r = arthro("optimize " + p.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("implant.bounds.thickness_mm"), std::string::npos) << r.out;  // 9 is beyond the family's 6
  write_text(p, "joint: " + sample_joint() + "\nimplant:\n  bounds: {thickness_mm: [2, 3], thicknes_mm: [2, 3]}\n");
  r = arthro("optimize " + p.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("did you mean 'implant.bounds.thickness_mm'"), std::string::npos) << r.out;
  write_text(p, "joint: " + sample_joint() + "\ncost:\n  laxity_band_deg: [4, 1]\n");
  r = arthro("sensitivity " + p.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("laxity_band_deg"), std::string::npos) << r.out;
  EXPECT_EQ(arthro("sensitivity " + write_study(dir).string() + " --out " + (dir / "o").string() + " --shard 3/2").code, 2);
  EXPECT_FALSE(fs::exists(dir / "o"));  // nothing made for bad input
  // A joint spec that does not exist: exit 2 before the output folder is made.
  write_text(p, "joint: missing_joint.yaml\n");
  r = arthro("optimize " + p.string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("missing_joint.yaml"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(StudyConfigCli, defaults_print_every_section) {
  const Result r = arthro("config defaults --study");
  ASSERT_EQ(r.code, 0);
  for (const char* key : {"joint:", "implant:", "optimize:", "cost:", "sensitivity:", "max_evaluations:", "cor_rms_per_mm:", "bootstrap:"})
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
}

}  // namespace
}  // namespace arthro::test
