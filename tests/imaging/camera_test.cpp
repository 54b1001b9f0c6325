// Camera calibration on real ChArUco photos (OpenCV's tutorial set, with its reference result).
#include "imaging/camera.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include <Eigen/Geometry>

#include "support/synthetic_photo.h"
#include "support/temp_dir.h"

namespace arthro::imaging {
namespace {

std::vector<std::string> board_photos() {
  std::vector<std::string> p;
  for (int i = 0; i < 4; ++i) p.push_back(std::string(ARTHRO_SOURCE_DIR) + "/tests/data/images/ocvcontrib_charuco_calib_img_0" + std::to_string(i) + ".jpg");
  return p;
}

TEST(Camera, charuco_calibration_matches_the_reference_intrinsics) {
  Progress progress;
  const Calibration c = calibrate_camera(board_photos(), parse_board("charuco:5x7:40:20:DICT_6X6_250"), progress);
  const Camera ref = read_camera(std::string(ARTHRO_SOURCE_DIR) + "/tests/data/images/ocvcontrib_tutorial_camera_charuco.yml");
  EXPECT_EQ(c.used.size(), 4u);
  EXPECT_LE(c.camera.reprojection_error_px, 0.5);
  EXPECT_NEAR(c.camera.K(0, 0) / ref.K(0, 0), 1.0, 0.02);
  EXPECT_NEAR(c.camera.K(1, 1) / ref.K(1, 1), 1.0, 0.02);
  EXPECT_EQ(c.camera.width, 640);
}

TEST(Camera, chessboard_calibration_recovers_a_known_camera) {
  test::TempDir dir;
  std::vector<std::string> photos;
  const double f = 900;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.35 * std::sin(k), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(0.35 * std::cos(1.3 * k), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    const Eigen::Vector3d centre_B(4 * 0.025, 2.5 * 0.025, 0);  // middle of the 9 x 6 corners
    const Eigen::Vector3d t = Eigen::Vector3d(0.01 * k - 0.02, 0.005 * k - 0.01, 0.55) - R * centre_B;
    photos.push_back((dir / ("cb" + std::to_string(k) + ".png")).string());
    test::render_chessboard_photo(800, 600, f, 9, 6, 0.025, R, t, 10 + k, photos.back());
  }
  Progress progress;
  const Calibration c = calibrate_camera(photos, parse_board("chessboard:9x6:25"), progress);
  EXPECT_EQ(c.used.size(), 6u);
  EXPECT_LE(c.camera.reprojection_error_px, 0.5);
  EXPECT_NEAR(c.camera.K(0, 0) / f, 1.0, 0.02);
  EXPECT_NEAR(c.camera.K(1, 1) / f, 1.0, 0.02);
  EXPECT_NEAR(c.camera.K(0, 2), 400, 8);
}

TEST(Camera, a_board_spec_that_does_not_match_is_refused) {
  Progress progress;
  EXPECT_THROW(calibrate_camera(board_photos(), parse_board("charuco:7x5:40:20:DICT_6X6_250"), progress), ProcessError);  // swapped
  EXPECT_THROW(calibrate_camera(board_photos(), parse_board("charuco:5x7:40:20:DICT_4X4_50"), progress), ProcessError);   // other dictionary
  for (const char* bad : {"charuco:5x7:40:20", "charuco:5x7:20:40:DICT_6X6_250", "chessboard:9:25", "charuco:5x7:40:20:DICT_9X9", "hexboard:5x7:1"})
    EXPECT_THROW(parse_board(bad), InputError) << bad;
}

TEST(Camera, yaml_round_trip_and_undistortion) {
  test::TempDir dir;
  Camera cam;
  cam.width = 640, cam.height = 480;
  cam.K << 450, 0, 320, 0, 455, 240, 0, 0, 1;
  cam.distortion = {0.1, -0.2, 0.001, 0.002, 0.05};
  cam.reprojection_error_px = 0.25;
  write_camera((dir / "cam.yml").string(), cam);
  const Camera back = read_camera((dir / "cam.yml").string());
  EXPECT_EQ((back.K - cam.K).norm(), 0.0);
  EXPECT_EQ(back.distortion, cam.distortion);
  // The principal point does not move; a corner point does, outward for k1 > 0 undone.
  const auto u = undistort({Eigen::Vector2d(320, 240), Eigen::Vector2d(600, 450)}, cam);
  EXPECT_LT((u[0] - Eigen::Vector2d(320, 240)).norm(), 1e-6);
  EXPECT_GT((u[1] - Eigen::Vector2d(600, 450)).norm(), 1.0);
  test::write_text(dir / "bad.yml", "%YAML:1.0\n---\nimage_width: 640\n");
  EXPECT_THROW(read_camera((dir / "bad.yml").string()), InputError);
}

}  // namespace
}  // namespace arthro::imaging
