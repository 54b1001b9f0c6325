// Marker detection and the laxity measurement on synthetic photos with known truth.
#include "imaging/markers.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "imaging/triangle.h"
#include "support/synthetic_photo.h"
#include "support/run_cli.h"
#include "support/temp_dir.h"

namespace arthro::imaging {
namespace {

using test::MarkerScene;
using test::TempDir;

// Lateral epicondyle, medial epicondyle, styloid, 0.6 m in front of the camera.
MarkerScene elbow_scene() {
  MarkerScene s;
  s.markers_C = {Eigen::Vector3d(-0.03, -0.12, 0.6), Eigen::Vector3d(0.03, -0.12, 0.62), Eigen::Vector3d(0.005, 0.15, 0.61)};
  s.normal_C = Eigen::Vector3d(0.1, 0, -1);
  return s;
}

// The same arm after a valgus load: the forearm (styloid) turns by `deg` about an axis through
// the epicondyles' midpoint, mostly along the view direction.
MarkerScene loaded(MarkerScene s, double deg) {
  const Eigen::Vector3d pivot = 0.5 * (s.markers_C[0] + s.markers_C[1]);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d(0.1, 0.05, 1).normalized()).toRotationMatrix();
  s.markers_C[2] = pivot + R * (s.markers_C[2] - pivot);
  s.seed += 17;
  return s;
}

Markers truth_markers(const std::array<Eigen::Vector2d, 3>& p) { return {p[0], p[1], p[2]}; }

std::vector<Eigen::Vector2d> centres(const Detection& d) {
  std::vector<Eigen::Vector2d> c;
  for (const auto& b : d.markers) c.push_back(b.centre_px);
  return c;
}

TEST(Markers, detects_three_markers_to_a_fraction_of_a_pixel_despite_blur_noise_and_light) {
  TempDir dir;
  const auto truth = test::render_marker_photo(elbow_scene(), (dir / "a.png").string());
  const Detection d = detect_markers((dir / "a.png").string(), MarkerConfig{});
  ASSERT_EQ(d.markers.size(), 3u);
  const Markers found = order_markers(centres(d), LateralSide::left);
  for (int i = 0; i < 3; ++i) EXPECT_LT((found[i] - truth[i]).norm(), 0.2) << "marker " << i + 1;
  EXPECT_EQ(d.width, 1600);
}

TEST(Markers, alpha_and_distortion_match_the_truth) {
  TempDir dir;
  for (double load_deg : {1.0, 4.0}) {
    const MarkerScene before = elbow_scene(), after = loaded(before, load_deg);
    const auto tb = test::render_marker_photo(before, (dir / "b.png").string());
    const auto ta = test::render_marker_photo(after, (dir / "a.png").string());
    const Laxity truth = laxity(truth_markers(tb), truth_markers(ta));
    const Laxity got = laxity(order_markers(centres(detect_markers((dir / "b.png").string(), MarkerConfig{})), LateralSide::left),
                              order_markers(centres(detect_markers((dir / "a.png").string(), MarkerConfig{})), LateralSide::left));
    EXPECT_NEAR(got.before_measure.angles_deg[1], truth.before_measure.angles_deg[1], 0.2) << load_deg;
    EXPECT_NEAR(got.after_measure.angles_deg[1], truth.after_measure.angles_deg[1], 0.2) << load_deg;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(got.distortion_deg[i], truth.distortion_deg[i], 0.1) << load_deg << " marker " << i + 1;
    EXPECT_GT(std::abs(truth.alpha_distortion_deg), 0.3 * load_deg);  // the load shows in alpha
  }
}

TEST(Markers, equilateral_test_triangle_tilted_5_degrees_reads_60_within_half_a_degree) {
  TempDir dir;
  MarkerScene s;
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d centre(0.0, 0.0, 0.6);
  for (int i = 0; i < 3; ++i) {
    const double a = -M_PI / 2 + 2 * M_PI * i / 3;
    s.markers_C[i] = centre + tilt * Eigen::Vector3d(0.09 * std::cos(a), 0.09 * std::sin(a), 0);
  }
  s.normal_C = tilt * Eigen::Vector3d(0, 0, -1);
  test::render_marker_photo(s, (dir / "t.png").string());
  const Detection d = detect_markers((dir / "t.png").string(), MarkerConfig{});
  ASSERT_EQ(d.markers.size(), 3u);
  const auto c = centres(d);
  const TriangleMeasure t = measure_triangle({c[0], c[1], c[2]}, "test triangle");
  for (double a : t.angles_deg) EXPECT_NEAR(a, 60.0, 0.5);
}

TEST(Markers, a_fourth_sticker_is_counted_and_an_unreadable_file_is_an_input_error) {
  TempDir dir;
  MarkerScene s = elbow_scene();
  s.extra_blobs = 1;
  test::render_marker_photo(s, (dir / "four.png").string());
  EXPECT_EQ(detect_markers((dir / "four.png").string(), MarkerConfig{}).markers.size(), 4u);
  test::write_text(dir / "not.png", "this is not an image");
  EXPECT_THROW(detect_markers((dir / "not.png").string(), MarkerConfig{}), InputError);
  EXPECT_THROW(detect_markers((dir / "missing.png").string(), MarkerConfig{}), InputError);
}

using CliRun = test::CliResult;

CliRun arthro(const std::string& args) { return test::run_arthro(ARTHRO_BINARY, args); }

TEST(LaxityCli, reports_the_contract_keys_and_writes_annotated_images) {
  TempDir dir;
  const MarkerScene before = elbow_scene(), after = loaded(before, 3.0);
  const auto tb = test::render_marker_photo(before, (dir / "before.png").string());
  const auto ta = test::render_marker_photo(after, (dir / "after.png").string());
  const Laxity truth = laxity(truth_markers(tb), truth_markers(ta));
  const CliRun r = arthro("laxity " + (dir / "before.png").string() + " " + (dir / "after.png").string() + " --annotate " + dir.path().string() + " --json " +
                       (dir / "lax.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(test::read_bytes(dir / "lax.json"));
  EXPECT_NEAR(j["alpha_distortion_deg"].get<double>(), truth.alpha_distortion_deg, 0.1);
  EXPECT_EQ(j["markers_px"]["before"].size(), 3u);
  EXPECT_EQ(j["angles_deg"]["after"].size(), 3u);
  EXPECT_EQ(j["distortion_deg"].size(), 3u);
  EXPECT_TRUE(j.contains("area_change_percent"));
  EXPECT_TRUE(std::filesystem::exists(dir / "before_annotated.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "after_annotated.png"));

  // Manual markers (the source's workflow) at the true centres give the true result.
  auto spec = [](const std::array<Eigen::Vector2d, 3>& p) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "\"%.4f,%.4f;%.4f,%.4f;%.4f,%.4f\"", p[0].x(), p[0].y(), p[1].x(), p[1].y(), p[2].x(), p[2].y());
    return std::string(buf);
  };
  // An ideal camera file (no distortion) changes nothing; one for another image size is refused.
  test::write_text(dir / "ideal.yml", "%YAML:1.0\n---\nimage_width: 1600\nimage_height: 1200\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1600., 0., 800., 0., 1600., 600., 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n");
  const CliRun ideal = arthro("laxity " + (dir / "before.png").string() + " " + (dir / "after.png").string() + " --camera " + (dir / "ideal.yml").string() + " --json -");
  ASSERT_EQ(ideal.code, 0) << ideal.out;
  EXPECT_NEAR(nlohmann::json::parse(ideal.out)["alpha_distortion_deg"].get<double>(), j["alpha_distortion_deg"].get<double>(), 1e-3);
  const CliRun vga = arthro("laxity " + (dir / "before.png").string() + " " + (dir / "after.png").string() + " --camera " + std::string(ARTHRO_SOURCE_DIR) +
                            "/tests/data/images/ocvcontrib_tutorial_camera_charuco.yml");
  EXPECT_EQ(vga.code, 2);
  EXPECT_NE(vga.out.find("640x480"), std::string::npos) << vga.out;

  const CliRun m = arthro("laxity " + (dir / "before.png").string() + " " + (dir / "after.png").string() + " --markers " + spec(tb) + " --markers " + spec(ta) +
                       " --json -");
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_NEAR(nlohmann::json::parse(m.out)["alpha_distortion_deg"].get<double>(), truth.alpha_distortion_deg, 1e-3);
}

TEST(LaxityCli, wrong_marker_count_exits_1_with_an_annotated_image_and_bad_input_exits_2) {
  TempDir dir;
  MarkerScene s = elbow_scene();
  test::render_marker_photo(s, (dir / "before.png").string());
  s.extra_blobs = 1;
  test::render_marker_photo(s, (dir / "after.png").string());
  const CliRun r = arthro("laxity " + (dir / "before.png").string() + " " + (dir / "after.png").string() + " --annotate " + dir.path().string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("found 4 markers, expected 3"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "after_markers.png"));
  // Different sizes.
  MarkerScene small = elbow_scene();
  small.width = 800, small.height = 600, small.focal_px = 800;
  test::render_marker_photo(small, (dir / "small.png").string());
  const CliRun sizes = arthro("laxity " + (dir / "before.png").string() + " " + (dir / "small.png").string());
  EXPECT_EQ(sizes.code, 2);
  EXPECT_NE(sizes.out.find("same camera"), std::string::npos) << sizes.out;
  test::write_text(dir / "bad.png", "nope");
  EXPECT_EQ(arthro("laxity " + (dir / "bad.png").string() + " " + (dir / "before.png").string()).code, 2);
  EXPECT_EQ(arthro("laxity " + (dir / "before.png").string() + " " + (dir / "before.png").string() + " --markers \"1,2;3,4\"").code, 2);
}

TEST(LaxityCli, session_gives_a_curve_over_flexion_with_a_plot) {
  TempDir dir;
  std::string table = "flexion_deg,before,after\n";
  for (int k = 0; k < 3; ++k) {
    MarkerScene b = elbow_scene();
    b.seed = 100 + k;
    const std::string nb = "b" + std::to_string(k) + ".png", na = "a" + std::to_string(k) + ".png";
    test::render_marker_photo(b, (dir / nb).string());
    test::render_marker_photo(loaded(b, 1.0 + k), (dir / na).string());
    table += std::to_string(30 + 30 * k) + "," + nb + "," + na + "\n";
  }
  test::write_text(dir / "session.csv", table);
  const CliRun r = arthro("laxity --session " + (dir / "session.csv").string() + " --json " + (dir / "s.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(test::read_bytes(dir / "s.json"));
  ASSERT_EQ(j["rows"].size(), 3u);
  EXPECT_EQ(j["rows"][2]["flexion_deg"].get<double>(), 90.0);
  EXPECT_GT(std::abs(j["rows"][2]["alpha_distortion_deg"].get<double>()), std::abs(j["rows"][0]["alpha_distortion_deg"].get<double>()));
  EXPECT_TRUE(std::filesystem::exists(dir / "s.curve.svg"));
  test::write_text(dir / "bad.csv", "flexion_deg,before,after\n30,missing.png,b0.png\n");
  const CliRun bad = arthro("laxity --session " + (dir / "bad.csv").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("bad.csv:line 2"), std::string::npos) << bad.out;
}

}  // namespace
}  // namespace arthro::imaging
