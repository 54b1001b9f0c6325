#pragma once
// Camera intrinsics: calibration from photos of a chessboard or ChArUco board, OpenCV YAML
// files, and undistortion of marker centres before the triangle's angles are measured.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/progress.h"

namespace arthro::imaging {

struct Camera {
  int width = 0, height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< fx 0 cx; 0 fy cy; 0 0 1 [px]
  std::vector<double> distortion;                    ///< k1 k2 p1 p2 [k3 ...] (OpenCV order)
  double reprojection_error_px = 0.0;
};

/// A calibration board: "chessboard:COLSxROWS:SQUARE_MM" (inner corners) or
/// "charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT" (squares; DICT e.g. DICT_6X6_250).
struct BoardSpec {
  enum class Kind { chessboard, charuco } kind = Kind::charuco;
  int cols = 0, rows = 0;
  double square_mm = 0, marker_mm = 0;
  std::string dictionary;
};
BoardSpec parse_board(const std::string& spec);

struct Calibration {
  Camera camera;
  std::vector<std::string> used, rejected;  ///< images the board was (not) found in
};

/// Calibrates from the images. InputError for an unreadable image, a bad board spec or images
/// of different sizes; ProcessError when fewer than 3 images show the board or the reprojection
/// error exceeds 2 px (the spec does not match the board).
Calibration calibrate_camera(const std::vector<std::string>& images, const BoardSpec& board, Progress& progress);

/// OpenCV FileStorage YAML with image_width, image_height, camera_matrix,
/// distortion_coefficients, avg_reprojection_error (what OpenCV's own tools write).
Camera read_camera(const std::string& path);
void write_camera(const std::string& path, const Camera& camera);

/// Pixel positions with the lens distortion removed (still in pixels of the same camera).
std::vector<Eigen::Vector2d> undistort(const std::vector<Eigen::Vector2d>& points_px, const Camera& camera);

}  // namespace arthro::imaging
