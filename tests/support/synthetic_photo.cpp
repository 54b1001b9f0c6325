#include "support/synthetic_photo.h"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace arthro::test {

Eigen::Vector2d project(const MarkerScene& s, const Eigen::Vector3d& p) {
  return {s.width / 2.0 + s.focal_px * p.x() / p.z(), s.height / 2.0 + s.focal_px * p.y() / p.z()};
}

std::array<Eigen::Vector2d, 3> render_marker_photo(const MarkerScene& s, const std::string& path) {
  constexpr int kSuper = 8;  // supersampling of each marker's edge
  cv::RNG rng(s.seed);
  // Skin: beige with a smooth blotchy texture.
  cv::Mat small(std::max(2, s.height / 80), std::max(2, s.width / 80), CV_32FC3);
  rng.fill(small, cv::RNG::NORMAL, cv::Scalar(0, 0, 0), cv::Scalar(10, 10, 10));
  cv::Mat img;
  cv::resize(small, img, cv::Size(s.width, s.height), 0, 0, cv::INTER_CUBIC);
  img += cv::Scalar(150, 175, 215);
  // Markers: each disc's outline projected (128 points), its coverage of every pixel computed
  // on a supersampled patch, then blended in. Pixel centres are at integer coordinates.
  const Eigen::Vector3d n = s.normal_C.normalized();
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  const cv::Vec3f colour(static_cast<float>(s.marker_bgr[0]), static_cast<float>(s.marker_bgr[1]), static_cast<float>(s.marker_bgr[2]));
  auto disc = [&](const Eigen::Vector3d& c) {
    std::vector<Eigen::Vector2d> outline;
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (int k = 0; k < 128; ++k) {
      const double a = 2 * M_PI * k / 128;
      const Eigen::Vector2d q = project(s, c + s.marker_radius_m * (std::cos(a) * u + std::sin(a) * v));
      outline.push_back(q);
      lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    }
    const int x0 = std::max(0, static_cast<int>(std::floor(lo.x())) - 2), y0 = std::max(0, static_cast<int>(std::floor(lo.y())) - 2);
    const int x1 = std::min(s.width - 1, static_cast<int>(std::ceil(hi.x())) + 2), y1 = std::min(s.height - 1, static_cast<int>(std::ceil(hi.y())) + 2);
    if (x1 <= x0 || y1 <= y0) return;
    const cv::Size patch(x1 - x0 + 1, y1 - y0 + 1);
    cv::Mat cover(patch.height * kSuper, patch.width * kSuper, CV_8U, cv::Scalar(0));
    std::vector<cv::Point> poly;
    for (const auto& q : outline) {
      // Original pixel x spans [x - 0.5, x + 0.5); supersampled pixel centres sit at
      // (i + 0.5) / kSuper - 0.5 + x0.
      const double sx = (q.x() - x0 + 0.5) * kSuper - 0.5, sy = (q.y() - y0 + 0.5) * kSuper - 0.5;
      poly.emplace_back(static_cast<int>(std::lround(sx * 16)), static_cast<int>(std::lround(sy * 16)));
    }
    cv::fillPoly(cover, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255), cv::LINE_8, 4);
    cv::Mat alpha;
    cv::resize(cover, alpha, patch, 0, 0, cv::INTER_AREA);
    for (int y = 0; y < patch.height; ++y)
      for (int x = 0; x < patch.width; ++x) {
        const float a = alpha.at<uchar>(y, x) / 255.0f;
        cv::Vec3f& px = img.at<cv::Vec3f>(y0 + y, x0 + x);
        px = px * (1 - a) + colour * a;
      }
  };
  for (const auto& c : s.markers_C) disc(c);
  for (int e = 0; e < s.extra_blobs; ++e) disc(s.markers_C[0] + Eigen::Vector3d(0.03 * (e + 1), -0.02, 0));
  if (s.uneven_light) {
    // Light falling off from the top-left corner: 1.1 to 0.7.
    for (int y = 0; y < img.rows; ++y) {
      auto* row = img.ptr<cv::Vec3f>(y);
      for (int x = 0; x < img.cols; ++x) row[x] *= static_cast<float>(1.1 - 0.4 * (0.5 * x / img.cols + 0.5 * y / img.rows));
    }
  }
  if (s.blur_px > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), s.blur_px);
  if (s.noise_sigma > 0) {
    cv::Mat noise(img.size(), CV_32FC3);
    rng.fill(noise, cv::RNG::NORMAL, cv::Scalar(0, 0, 0), cv::Scalar(s.noise_sigma, s.noise_sigma, s.noise_sigma));
    img += noise;
  }
  cv::Mat out;
  img.convertTo(out, CV_8UC3);
  if (!cv::imwrite(path, out)) throw std::runtime_error("cannot write " + path);
  return {project(s, s.markers_C[0]), project(s, s.markers_C[1]), project(s, s.markers_C[2])};
}

void render_chessboard_photo(int width, int height, double f, int cols, int rows, double square, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                             std::uint64_t seed, const std::string& path) {
  // The board as a texture: (cols + 1) x (rows + 1) squares plus a one-square white border,
  // 40 texture pixels per square.
  constexpr int kPx = 40;
  const int tw = (cols + 3) * kPx, th = (rows + 3) * kPx;
  cv::Mat board(th, tw, CV_8U, cv::Scalar(255));
  for (int r = 0; r < rows + 1; ++r)
    for (int c = 0; c < cols + 1; ++c)
      if ((r + c) % 2 == 0) cv::rectangle(board, cv::Rect((c + 1) * kPx, (r + 1) * kPx, kPx, kPx), cv::Scalar(0), cv::FILLED);
  // Texture pixel (u, v) centre -> board point ((u + 0.5) / kPx - 2, (v + 0.5) / kPx - 2) squares
  // from the first inner corner; then into the image with K [r1 r2 t].
  Eigen::Matrix3d S;
  S << square / kPx, 0, square * (0.5 / kPx - 2), 0, square / kPx, square * (0.5 / kPx - 2), 0, 0, 1;
  Eigen::Matrix3d K;
  K << f, 0, width / 2.0, 0, f, height / 2.0, 0, 0, 1;
  Eigen::Matrix3d P;
  P.col(0) = R.col(0), P.col(1) = R.col(1), P.col(2) = t;
  const Eigen::Matrix3d H = K * P * S;
  cv::Mat Hcv(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Hcv.at<double>(i, j) = H(i, j);
  cv::Mat img(height, width, CV_8U, cv::Scalar(90));
  cv::warpPerspective(board, img, Hcv, img.size(), cv::INTER_AREA, cv::BORDER_TRANSPARENT);
  cv::Mat f32;
  img.convertTo(f32, CV_32F);
  cv::GaussianBlur(f32, f32, cv::Size(0, 0), 0.7);
  cv::RNG rng(seed);
  cv::Mat noise(f32.size(), CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  f32 += noise;
  f32.convertTo(img, CV_8U);
  if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write " + path);
}

}  // namespace arthro::test
