// `arthro run` on the sample elbow at a CI budget (the humerus rebuilt from its scan, a
// four-evaluation optimisation): stages, cache hits and misses, resume after a failed stage and
// after kill -9, --from / --only / --force, config errors, determinism.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "pipeline/joint_config.h"
#include "support/cli_test.h"

namespace arthro::test {
namespace {

using nlohmann::json;

// A pipeline on the sample: the humerus from its scan (ulna and radius keep the joint spec's
// meshes), two free parameters, four evaluations; `extra` is appended (more sections).
std::string pipeline_yaml(int evaluations = 4, const std::string& extra = "") {
  return "joint: " + sample_file("joint.yaml") +
         "\nscans:\n  bones:\n    - {bone: humerus, scan: " + sample_file("scans/humerus_scan.xyz") + ", reference: " + sample_file("truth/humerus_truth.stl") +
         "}\nimplant:\n  start: fit\n  free: [axis_offset_y_mm, capitellum_sagittal_radius_mm]\n"
         "  bounds: {axis_offset_y_mm: [-2, 2], capitellum_sagittal_radius_mm: [10, 13]}\n  edge_mm: 1.5\n"
         "optimize:\n  max_evaluations: " + std::to_string(evaluations) + "\n  initial_step: 0.15\n"
         "report:\n  playback_frames: 20\n" + extra;
}

// stage name -> "ran", "cached" or "off", from run --json.
std::map<std::string, std::string> statuses(const fs::path& run_json) {
  std::map<std::string, std::string> out;
  const json run = read_json(run_json);
  for (const auto& s : run["stages"]) out[s["stage"]] = s["status"];
  return out;
}

std::string run(const TempDir& dir, const std::string& config, const std::string& flags = "", const std::string& out = "out") {
  return "run " + (dir / config).string() + " --out " + (dir / out).string() + " -q --json " + (dir / "run.json").string() + flags;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

TEST(RunCli, runs_every_stage_then_reuses_them_and_reruns_only_what_a_change_touches) {
  TempDir dir;
  write_text(dir / "p.yaml", pipeline_yaml());
  const Result first = arthro(run(dir, "p.yaml"));
  ASSERT_EQ(first.code, 0) << first.out;
  const fs::path out = dir / "out";
  auto s = statuses(dir / "run.json");
  for (const char* stage : {"reconstruct", "joint", "native", "optimize", "export", "report"}) EXPECT_EQ(s[stage], "ran") << stage;
  EXPECT_EQ(s["sensitivity"], "off");
  for (const char* d : {"01-reconstruct", "02-joint", "03-native", "04-optimize", "06-export", "07-report"}) {
    const json st = read_json(out / d / "stage.json");
    EXPECT_EQ(st["status"], "ok") << d;
    EXPECT_EQ(st["key"].get<std::string>().size(), 64u) << d;
    EXPECT_TRUE(st.contains("seconds")) << d;
    EXPECT_EQ(st["arthro_version"], read_json(out / "report.json")["arthro_version"]);
    EXPECT_TRUE(st["config"].contains("file")) << d;
  }
  EXPECT_FALSE(fs::exists(out / "05-sensitivity"));
  for (const char* f : {"01-reconstruct/humerus.stl", "01-reconstruct/humerus_accuracy.json", "03-native/analysis.json", "04-optimize/best.yaml",
                        "06-export/implant.stl", "06-export/implant.3mf", "06-export/implanted_bone.stl", "report.html", "report.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const json report = read_json(out / "report.json");
  EXPECT_LT(report["reconstruction"]["humerus"]["to_reference_mm"]["mean"].get<double>(), 0.1);
  EXPECT_EQ(report["optimization"]["evaluations"], 4);
  EXPECT_EQ(report["optimization"]["history"].size(), 4u);
  EXPECT_TRUE(report["export"]["implant.stl"]["printable"].get<bool>());
  EXPECT_GT(report["native"]["rom_deg"]["flexion"].get<double>(), 90.0);
  EXPECT_TRUE(report["native"]["laxity_deg"].contains("load_7N"));
  EXPECT_TRUE(report["implanted"]["laxity_deg"].contains("load_7N"));
  const std::string report_bytes = read_bytes(out / "report.json"), implant = read_bytes(out / "06-export/implant.stl");
  const std::string native_plot = read_bytes(out / "03-native/analyze.valgus_varus.svg");
  EXPECT_NE(native_plot, "");

  // The same config again: everything from the cache, the same bytes.
  const Result again = arthro(run(dir, "p.yaml"));
  ASSERT_EQ(again.code, 0) << again.out;
  for (const auto& [stage, status] : statuses(dir / "run.json")) EXPECT_TRUE(status == "cached" || status == "off") << stage << " " << status;
  EXPECT_EQ(read_bytes(out / "report.json"), report_bytes);

  // Only the optimiser's budget changes: reconstruction, joint and native simulation are reused.
  write_text(dir / "p.yaml", pipeline_yaml(5));
  ASSERT_EQ(arthro(run(dir, "p.yaml")).code, 0);
  s = statuses(dir / "run.json");
  for (const char* stage : {"reconstruct", "joint", "native"}) EXPECT_EQ(s[stage], "cached") << stage;
  for (const char* stage : {"optimize", "export", "report"}) EXPECT_EQ(s[stage], "ran") << stage;
  EXPECT_EQ(read_json(out / "report.json")["optimization"]["evaluations"], 5);
  EXPECT_NE(read_json(out / "04-optimize/stage.json")["config"]["optimize"].get<std::string>().find("max_evaluations: 5"), std::string::npos);

  // --only report reruns just the report (same bytes: it is deterministic); --from native reruns
  // native onwards; --force everything. Back at four evaluations, the implant is the same bytes.
  write_text(dir / "p.yaml", pipeline_yaml(4));
  ASSERT_EQ(arthro(run(dir, "p.yaml")).code, 0);
  EXPECT_EQ(read_bytes(out / "06-export/implant.stl"), implant);
  const std::string before = read_bytes(out / "report.json");
  ASSERT_EQ(arthro(run(dir, "p.yaml", " --only report")).code, 0);
  s = statuses(dir / "run.json");
  EXPECT_EQ(s["report"], "ran");
  EXPECT_EQ(s.count("optimize"), 0u);
  EXPECT_EQ(read_bytes(out / "report.json"), before);
  ASSERT_EQ(arthro(run(dir, "p.yaml", " --from export")).code, 0);
  s = statuses(dir / "run.json");
  EXPECT_EQ(s["optimize"], "cached");
  EXPECT_EQ(s["export"], "ran");
  EXPECT_EQ(read_bytes(out / "06-export/implant.stl"), implant);

  // Both models: the native stage reruns with the dynamic model beside the study's equilibrium
  // one, the optimisation stays cached, and the report carries the dynamic model's table.
  EXPECT_TRUE(report["native_targets_beside"].is_null());
  write_text(dir / "p.yaml", pipeline_yaml(4, "stages:\n  both_models: true\n"));
  const Result both = arthro(run(dir, "p.yaml"));
  ASSERT_EQ(both.code, 0) << both.out;
  s = statuses(dir / "run.json");
  for (const char* stage : {"reconstruct", "joint", "optimize"}) EXPECT_EQ(s[stage], "cached") << stage;
  for (const char* stage : {"native", "report"}) EXPECT_EQ(s[stage], "ran") << stage;
  EXPECT_TRUE(fs::exists(out / "03-native/analysis_dynamic.json"));
  EXPECT_EQ(read_bytes(out / "03-native/analyze.valgus_varus.svg"), native_plot);  // the study model's plots, not the dynamic one's
  const json beside = read_json(out / "report.json");
  EXPECT_EQ(beside["model"], "equilibrium");
  EXPECT_EQ(beside["native_targets"], report["native_targets"]);  // the study model's table as before
  ASSERT_TRUE(beside["native_targets_beside"].is_object());
  EXPECT_EQ(beside["native_targets_beside"]["model"], "dynamic");
  ASSERT_EQ(beside["native_targets_beside"]["targets"].size(), report["native_targets"].size());
  EXPECT_EQ(beside["native_targets_beside"]["targets"], read_json(out / "03-native/analysis_dynamic.json")["elbow_targets"]);
  EXPECT_NE(beside["native_targets_beside"]["targets"], beside["native_targets"]);
}

// scans.adapt: the joint spec carried onto the reconstructed bones (arthro joint adapt) instead
// of the meshes swapped under its landmarks. The sample's own three scans, so the adapted joint
// must come back as the sample's: the forearm where the spec has it, every stage on the adapted
// spec.
TEST(RunCli, scans_of_another_patient_adapt_the_joint_and_every_stage_runs_on_it) {
  TempDir dir;
  std::string scans = "scans:\n  adapt: true\n  bones:\n";
  for (const char* bone : {"humerus", "ulna", "radius"})
    scans += "    - {bone: " + std::string(bone) + ", scan: " + sample_file("scans/" + std::string(bone) + "_scan.xyz") + "}\n";
  std::string config = pipeline_yaml(3);
  config.replace(config.find("scans:"), config.find("implant:") - config.find("scans:"), scans);
  write_text(dir / "p.yaml", config);
  const Result r = arthro(run(dir, "p.yaml"));
  ASSERT_EQ(r.code, 0) << r.out;
  auto s = statuses(dir / "run.json");
  for (const char* stage : {"reconstruct", "joint", "native", "optimize", "export", "report"}) EXPECT_EQ(s[stage], "ran") << stage;
  const fs::path joint = dir / "out" / "02-joint";
  EXPECT_EQ(read_json(joint / "stage.json")["outputs"]["patient_spec"], "patient.yaml");
  const json adapt = read_json(joint / "adapt.json");
  for (const char* bone : {"humerus", "ulna", "radius"}) {
    SCOPED_TRACE(bone);
    EXPECT_LT(adapt["bones"][bone]["residuals_mm"]["template_to_patient"]["p95"].get<double>(), 0.3);
    EXPECT_NEAR(adapt["bones"][bone]["scale"].get<double>(), 1.0, 0.01);
  }
  const sim::JointSpec sample = pipeline::load_joint_spec(sample_file("joint.yaml")), adapted = pipeline::load_joint_spec(joint / "patient.yaml");
  for (std::size_t i = 0; i < sample.anatomy.bones.size(); ++i) {
    SCOPED_TRACE(sample.anatomy.bones[i].name);
    EXPECT_LT((sample.anatomy.bones[i].X_WB.translation() - adapted.anatomy.bones[i].X_WB.translation()).norm(), 0.2e-3);
    EXPECT_EQ(adapted.anatomy.bones[i].mesh_file, joint / ("patient." + sample.anatomy.bones[i].name + ".stl"));
  }
  EXPECT_EQ(read_json(joint / "joint.json")["spec"], (joint / "patient.yaml").string());
  // The report carries the adaptation: per bone the fit as adapt.json has it, and the carried
  // point farthest off the patient's bone.
  const json report = read_json(dir / "out" / "report.json");
  ASSERT_TRUE(report["adaptation"].is_object()) << report.dump();
  EXPECT_EQ(report["adaptation"]["side"], adapt["side"]);
  for (const char* bone : {"humerus", "ulna", "radius"}) {
    SCOPED_TRACE(bone);
    const json& b = report["adaptation"]["bones"][bone];
    EXPECT_EQ(b["residuals_mm"], adapt["bones"][bone]["residuals_mm"]);
    EXPECT_EQ(b["points"], adapt["bones"][bone]["points"].size());
    double worst = 0;
    for (const auto& p : adapt["bones"][bone]["points"]) worst = std::max(worst, std::abs(p["patient_off_surface_mm"].get<double>()));
    EXPECT_DOUBLE_EQ(b["worst_point"]["patient_off_surface_mm"].get<double>(), worst);
  }
  EXPECT_TRUE(report["adaptation"]["bones"]["humerus"]["seated_on"].is_null());
  EXPECT_TRUE(report["adaptation"]["bones"]["ulna"]["seated_on"].is_string());

  // Adapting needs every bone scanned.
  write_text(dir / "q.yaml", replaced(pipeline_yaml(), "scans:\n", "scans:\n  adapt: true\n"));
  const Result partial = arthro(run(dir, "q.yaml", "", "out2"));
  EXPECT_EQ(partial.code, 2) << partial.out;
  EXPECT_NE(partial.out.find("not scanned: ulna, radius"), std::string::npos) << partial.out;
  EXPECT_FALSE(fs::exists(dir / "out2"));
}

TEST(RunCli, a_failed_stage_stops_the_run_keeps_earlier_stages_and_the_next_run_resumes_from_it) {
  TempDir dir;
  // A wall the implant cannot have: the export stage fails (exit 1) after the optimisation.
  // The dynamic model: this run is CI's sanitizer pass over every stage, where Bullet (not
  // instrumented) is many times faster than the equilibrium model's own code; the equilibrium
  // model runs every stage in runs_every_stage_then_reuses_them (Release pass).
  write_text(dir / "p.yaml", pipeline_yaml(3, "export:\n  profile: ebm_ti6al4v\n  min_wall_mm: 20\nmodel: dynamic\n"));
  const Result failed = arthro(run(dir, "p.yaml"));
  EXPECT_EQ(failed.code, 1) << failed.out;
  EXPECT_NE(failed.out.find("stage 06-export failed"), std::string::npos) << failed.out;
  EXPECT_NE(failed.out.find("wall"), std::string::npos) << failed.out;
  const fs::path out = dir / "out";
  for (const char* d : {"01-reconstruct", "02-joint", "03-native", "04-optimize"}) EXPECT_EQ(read_json(out / d / "stage.json")["status"], "ok") << d;
  const json st = read_json(out / "06-export/stage.json");
  EXPECT_EQ(st["status"], "failed");
  EXPECT_NE(st["error"].get<std::string>().find("wall"), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "06-export/implant.stl"));
  EXPECT_FALSE(fs::exists(out / "report.html"));

  write_text(dir / "p.yaml", pipeline_yaml(3, "export:\n  profile: ebm_ti6al4v\nmodel: dynamic\n"));
  const Result fixed = arthro(run(dir, "p.yaml"));
  ASSERT_EQ(fixed.code, 0) << fixed.out;
  auto s = statuses(dir / "run.json");
  for (const char* stage : {"reconstruct", "joint", "native", "optimize"}) EXPECT_EQ(s[stage], "cached") << stage;
  EXPECT_EQ(s["export"], "ran");
  EXPECT_EQ(s["report"], "ran");
  EXPECT_TRUE(fs::exists(out / "report.html"));
}

TEST(RunCli, killed_in_the_optimisation_it_leaves_complete_stages_and_resumes_to_the_same_result) {
  TempDir dir;
  write_text(dir / "p.yaml", pipeline_yaml(6));
  // Uninterrupted reference.
  ASSERT_EQ(arthro("run " + (dir / "p.yaml").string() + " --out " + (dir / "ref").string() + " -q").code, 0);
  // kill -9 once the optimisation has logged an evaluation.
  const std::string cmd = std::string(ARTHRO_BINARY) + " run " + (dir / "p.yaml").string() + " --out " + (dir / "cut").string() + " -q";
  const fs::path history = dir / "cut" / "04-optimize" / "history.csv";
  run_killed_when(cmd, has_lines(history.string(), 4));
  ASSERT_TRUE(fs::exists(history));
  EXPECT_EQ(read_json(dir / "cut" / "04-optimize" / "stage.json")["status"], "running");
  EXPECT_FALSE(fs::exists(dir / "cut" / "report.html"));
  for (const auto& e : fs::recursive_directory_iterator(dir / "cut")) EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();

  const Result resumed = arthro(run(dir, "p.yaml", "", "cut"));
  ASSERT_EQ(resumed.code, 0) << resumed.out;
  auto s = statuses(dir / "run.json");
  EXPECT_EQ(s["reconstruct"], "cached");
  EXPECT_EQ(s["optimize"], "ran");
  for (const char* f : {"04-optimize/history.csv", "04-optimize/best.yaml", "06-export/implant.stl", "06-export/implant.3mf"})
    EXPECT_EQ(read_bytes(dir / "cut" / f), read_bytes(dir / "ref" / f)) << f;
}

TEST(RunCli, config_errors_exit_2_name_the_key_and_write_nothing) {
  TempDir dir;
  const auto check = [&](const std::string& yaml, const std::string& expected) {
    write_text(dir / "bad.yaml", yaml);
    const Result r = arthro("run " + (dir / "bad.yaml").string() + " --out " + (dir / "out").string());
    EXPECT_EQ(r.code, 2) << yaml << r.out;
    EXPECT_NE(r.out.find(expected), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("bad.yaml"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "out"));
  };
  check(pipeline_yaml() + "exprot:\n  profile: sla_resin\n", "did you mean 'export'");
  check(pipeline_yaml() + "export:\n  profil: sla_resin\n", "did you mean 'export.profile'");
  check(pipeline_yaml() + "export:\n  profile: ebm_ti6al4\n", "did you mean 'ebm_ti6al4v'");
  check(replaced(pipeline_yaml(), "playback_frames: 20", "playback_frames: 1"), "playback_frames");
  check(pipeline_yaml() + "report:\n  playback_frames: 30\n", "appears twice");
  check(pipeline_yaml() + "stages:\n  sensitivity: maybe\n", "sensitivity");
  check(pipeline_yaml() + "stages:\n  both_models: perhaps\n", "both_models");
  check(replaced(pipeline_yaml(), "edge_mm: 1.5", "edge_m: 1.5"), "did you mean 'implant.edge_mm'");  // the unit is in the key
  check(replaced(pipeline_yaml(), "max_evaluations: 4", "max_evaluations: -4"), "max_evaluations");
  check(replaced(pipeline_yaml(), "bone: humerus", "bone: femur"), "'femur' is not a bone");
  check(replaced(pipeline_yaml(), "scans/humerus_scan.xyz", "scans/no_such_scan.xyz"), "no_such_scan.xyz");

  write_text(dir / "p.yaml", pipeline_yaml());
  for (const std::string flags : {" --only reconstrct", " --from optimize --only report"}) {
    const Result r = arthro("run " + (dir / "p.yaml").string() + " --out " + (dir / "out").string() + flags);
    EXPECT_EQ(r.code, 2) << flags << r.out;
  }
  EXPECT_NE(arthro("run " + (dir / "p.yaml").string() + " --out " + (dir / "out").string() + " --only reconstrct").out.find("did you mean 'reconstruct'"),
            std::string::npos);
  // --only a stage whose inputs were never made.
  const Result only = arthro("run " + (dir / "p.yaml").string() + " --out " + (dir / "out").string() + " --only export");
  EXPECT_EQ(only.code, 2) << only.out;
  EXPECT_NE(only.out.find("run without --only first"), std::string::npos) << only.out;
}

TEST(RunCli, config_defaults_pipeline_prints_the_pipeline_and_study_sections) {
  const Result r = arthro("config defaults --pipeline");
  ASSERT_EQ(r.code, 0);
  for (const char* key : {"scans:", "stages:", "export:", "report:", "playback_frames", "implant:", "optimize:", "cost:", "sensitivity:"})
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
}

}  // namespace
}  // namespace arthro::test
