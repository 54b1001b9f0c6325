// report.html in headless Chromium (Debian's chromium, driven by playwright-core from the build
// tree's npm install): it loads offline with no console errors, its charts and 3D view render
// and play, and every number it shows equals report.json's. The checks are in report_check.cjs.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/run_cli.h"
#include "support/temp_dir.h"

namespace arthro {
namespace {

using test::TempDir;
using test::write_text;
namespace fs = std::filesystem;

std::string sample(const std::string& file) { return test::source_path("samples/elbow/" + file).string(); }

// The sample pipeline at a CI budget with the sensitivity study `sensitivity` (YAML) and more
// `stages` keys, its report opened and checked; returns the checker's summary. With `adapt`
// all three bones are scanned and the joint spec is adapted onto them (scans.adapt).
nlohmann::json check_sample_report(const std::string& sensitivity, const std::string& stages = "", bool adapt = false) {
  TempDir dir;
  std::string scans = "scans:\n" + std::string(adapt ? "  adapt: true\n" : "") + "  bones:\n    - {bone: humerus, scan: " + sample("scans/humerus_scan.xyz") +
                      ", reference: " + sample("truth/humerus_truth.stl") + "}\n";
  if (adapt)
    for (const char* bone : {"ulna", "radius"}) scans += "    - {bone: " + std::string(bone) + ", scan: " + sample("scans/" + std::string(bone) + "_scan.xyz") + "}\n";
  write_text(dir / "p.yaml", "joint: " + sample("joint.yaml") + "\n" + scans +
                                 "stages:\n  sensitivity: true\n" + stages + "implant:\n  free: [axis_offset_y_mm, capitellum_sagittal_radius_mm]\n"
                                 "  bounds: {axis_offset_y_mm: [-2, 2], capitellum_sagittal_radius_mm: [10, 13]}\n  edge_mm: 1.5\n"
                                 "optimize:\n  max_evaluations: 3\nsensitivity:\n" + sensitivity + "report:\n  playback_frames: 20\n");
  const auto run = test::run_arthro(ARTHRO_BINARY, "run " + (dir / "p.yaml").string() + " --out " + (dir / "out").string() + " -q");
  EXPECT_EQ(run.code, 0) << run.out;
  if (run.code != 0) return nullptr;
  const auto check = test::run_command("NODE_PATH=" ARTHRO_WEB_MODULES " node " + test::source_path("tests/pipeline/report_check.cjs").string() + " " +
                                       (dir / "out/report.html").string() + " " + (dir / "out/report.json").string() + " " + (dir / "shots").string());
  EXPECT_EQ(check.code, 0) << check.out;
  const auto start = check.out.find('{');
  EXPECT_NE(start, std::string::npos) << check.out;
  if (start == std::string::npos) return nullptr;
  return nlohmann::json::parse(check.out.substr(start));
}

TEST(ReportBrowser, the_report_loads_offline_renders_plays_and_shows_report_json_numbers) {
  ASSERT_TRUE(fs::exists("/usr/bin/chromium")) << "Debian's chromium is needed for this test: scripts/install-deps.sh installs it";
  // A local sensitivity study so its charts are there; both joint models in the elbow table.
  const auto summary = check_sample_report("  method: local\n  step_fraction: 0.1\n", "  both_models: true\n");
  ASSERT_TRUE(summary.is_object());
  EXPECT_GE(summary["numbers_checked"].get<int>(), 50);
  EXPECT_GE(summary["charts"].get<int>(), 6);  // valgus, laxity, COR, moment arms, history, sensitivity
  EXPECT_EQ(summary["network_requests"], 0);
  EXPECT_GE(summary["elbow_targets"].get<int>(), 9);
  EXPECT_EQ(summary["elbow_targets_beside"], summary["elbow_targets"]);
}

// Sobol indices from the polynomial chaos surrogate: index bars, and each output's Q² shown.
TEST(ReportBrowser, a_polynomial_chaos_study_and_an_adapted_joint_show_their_indices_surrogates_and_fit) {
  ASSERT_TRUE(fs::exists("/usr/bin/chromium")) << "Debian's chromium is needed for this test: scripts/install-deps.sh installs it";
  // And a joint spec adapted onto the patient's three scanned bones: its section shows each bone.
  const auto summary = check_sample_report("  method: pce\n  degree: 1\n  samples: 4\n  bootstrap: 20\n", "", true);
  ASSERT_TRUE(summary.is_object());
  EXPECT_GE(summary["charts"].get<int>(), 6);
  EXPECT_EQ(summary["network_requests"], 0);
  EXPECT_EQ(summary["adaptation_rows"], 3);
}

}  // namespace
}  // namespace arthro
