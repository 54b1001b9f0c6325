#pragma once
// Synthetic photographs of skin markers for the imaging tests and benchmark: discs at known 3D
// positions seen by a pinhole camera, on a skin-like background, with uneven light, blur and
// noise. The truth is the projection of each disc's centre.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>

namespace arthro::test {

struct MarkerScene {
  int width = 1600, height = 1200;
  double focal_px = 1600;                         ///< principal point at the image centre
  std::array<Eigen::Vector3d, 3> markers_C{};     ///< disc centres, camera frame [m] (z forward)
  Eigen::Vector3d normal_C{0, 0, -1};             ///< the skin's normal at the markers
  double marker_radius_m = 0.006;
  std::array<int, 3> marker_bgr{60, 190, 40};     ///< green sticker
  double blur_px = 1.2;
  double noise_sigma = 4.0;
  bool uneven_light = true;
  int extra_blobs = 0;                            ///< more stickers of the same colour (to test miscounts)
  std::uint64_t seed = 1;
};

/// Writes the photo (PNG or JPEG by extension); returns the projected centres [px].
std::array<Eigen::Vector2d, 3> render_marker_photo(const MarkerScene& scene, const std::string& path);

/// A photo of a chessboard (cols x rows inner corners, square_m) lying in the board plane at
/// pose (R_CB, t_CB), seen by a pinhole camera of focal f_px at the image centre (no lens
/// distortion), anti-aliased, with a little blur and noise.
void render_chessboard_photo(int width, int height, double f_px, int cols, int rows, double square_m, const Eigen::Matrix3d& R_CB,
                             const Eigen::Vector3d& t_CB, std::uint64_t seed, const std::string& path);

/// Pinhole projection with the scene's camera.
Eigen::Vector2d project(const MarkerScene& scene, const Eigen::Vector3d& p_C);

}  // namespace arthro::test
