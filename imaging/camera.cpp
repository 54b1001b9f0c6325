#include "imaging/camera.h"

#include <filesystem>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "imaging/internal/image_io.h"

namespace arthro::imaging {

namespace {

constexpr double kMaxReprojectionErrorPx = 2.0;

int dictionary_id(const std::string& name) {
  static const std::pair<const char*, int> known[] = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},     {"DICT_4X4_100", cv::aruco::DICT_4X4_100},   {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000}, {"DICT_5X5_50", cv::aruco::DICT_5X5_50},     {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},   {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000}, {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
      {"DICT_6X6_100", cv::aruco::DICT_6X6_100},   {"DICT_6X6_250", cv::aruco::DICT_6X6_250},   {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},     {"DICT_7X7_100", cv::aruco::DICT_7X7_100},   {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000}, {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL}};
  for (const auto& [n, id] : known)
    if (name == n) return id;
  throw InputError("--board: unknown ArUco dictionary '" + name + "' (e.g. DICT_4X4_50, DICT_6X6_250, DICT_ARUCO_ORIGINAL)");
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, sep)) out.push_back(item);
  return out;
}

double positive_number(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(v > 0) || !std::isfinite(v)) throw InputError("--board: " + what + " '" + text + "' must be a positive number");
  return v;
}

}  // namespace

BoardSpec parse_board(const std::string& spec) {
  const auto parts = split(spec, ':');
  BoardSpec b;
  const std::string usage = " (chessboard:COLSxROWS:SQUARE_MM or charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT)";
  if (parts.empty() || (parts[0] != "chessboard" && parts[0] != "charuco")) throw InputError("--board " + spec + ": unknown board" + usage);
  b.kind = parts[0] == "chessboard" ? BoardSpec::Kind::chessboard : BoardSpec::Kind::charuco;
  if (parts.size() != (b.kind == BoardSpec::Kind::chessboard ? 3u : 5u)) throw InputError("--board " + spec + ": wrong number of fields" + usage);
  const auto size = split(parts[1], 'x');
  if (size.size() != 2) throw InputError("--board " + spec + ": size '" + parts[1] + "' must be COLSxROWS");
  b.cols = static_cast<int>(positive_number(size[0], "columns"));
  b.rows = static_cast<int>(positive_number(size[1], "rows"));
  if (b.cols < 2 || b.rows < 2 || b.cols > 100 || b.rows > 100) throw InputError("--board " + spec + ": columns and rows must be 2 to 100");
  b.square_mm = positive_number(parts[2], "square size");
  if (b.kind == BoardSpec::Kind::charuco) {
    b.marker_mm = positive_number(parts[3], "marker size");
    if (b.marker_mm >= b.square_mm) throw InputError("--board " + spec + ": the marker must be smaller than the square");
    b.dictionary = parts[4];
    dictionary_id(b.dictionary);
  }
  return b;
}

Calibration calibrate_camera(const std::vector<std::string>& images, const BoardSpec& board, Progress& progress) {
  auto step = progress.step("calibrate");
  Calibration result;
  cv::Size size;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<int>> charuco_ids;
  cv::Ptr<cv::aruco::Dictionary> dict;
  cv::Ptr<cv::aruco::CharucoBoard> charuco;
  if (board.kind == BoardSpec::Kind::charuco) {
    dict = cv::aruco::getPredefinedDictionary(dictionary_id(board.dictionary));
    charuco = cv::aruco::CharucoBoard::create(board.cols, board.rows, static_cast<float>(board.square_mm), static_cast<float>(board.marker_mm), dict);
  }
  for (std::size_t i = 0; i < images.size(); ++i) {
    const std::string& path = images[i];
    const cv::Mat grey = internal::read_image(path, internal::Pixels::grey);
    if (size.area() == 0) size = grey.size();
    if (grey.size() != size) {
      std::ostringstream msg;
      msg << "is " << grey.cols << "x" << grey.rows << " but the first image is " << size.width << "x" << size.height << ": one camera, one size";
      throw InputError(path, "", msg.str());
    }
    if (board.kind == BoardSpec::Kind::chessboard) {
      std::vector<cv::Point2f> corners;
      const cv::Size pattern(board.cols, board.rows);
      if (!cv::findChessboardCorners(grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
        result.rejected.push_back(path);
        continue;
      }
      cv::cornerSubPix(grey, corners, cv::Size(11, 11), cv::Size(-1, -1), cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
      std::vector<cv::Point3f> obj;
      for (int r = 0; r < board.rows; ++r)
        for (int c = 0; c < board.cols; ++c) obj.emplace_back(static_cast<float>(c * board.square_mm), static_cast<float>(r * board.square_mm), 0.f);
      image_points.push_back(corners);
      object_points.push_back(obj);
    } else {
      std::vector<std::vector<cv::Point2f>> marker_corners;
      std::vector<int> marker_ids;
      cv::aruco::detectMarkers(grey, dict, marker_corners, marker_ids);
      std::vector<cv::Point2f> corners;
      std::vector<int> ids;
      if (!marker_ids.empty()) cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, charuco, corners, ids);
      if (ids.size() < 6) {
        result.rejected.push_back(path);
        continue;
      }
      image_points.push_back(corners);
      charuco_ids.push_back(ids);
    }
    result.used.push_back(path);
    step.update(static_cast<double>(i + 1) / images.size());
  }
  if (result.used.size() < 3)
    throw ProcessError("camera calibration needs the board in at least 3 images; it was found in " + std::to_string(result.used.size()) + " of " +
                       std::to_string(images.size()) + " (check --board: columns x rows, dictionary)");
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  double rms = 0;
  if (board.kind == BoardSpec::Kind::chessboard) rms = cv::calibrateCamera(object_points, image_points, size, K, dist, rvecs, tvecs);
  else rms = cv::aruco::calibrateCameraCharuco(image_points, charuco_ids, charuco, size, K, dist, rvecs, tvecs);
  Camera& cam = result.camera;
  cam.width = size.width;
  cam.height = size.height;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) cam.K(r, c) = K.at<double>(r, c);
  for (int i = 0; i < static_cast<int>(dist.total()); ++i) cam.distortion.push_back(dist.at<double>(i));
  cam.reprojection_error_px = rms;
  // A board spec that does not match the photos (columns and rows swapped, say) still
  // "calibrates", to tens of pixels of error and absurd focal lengths: refuse it.
  if (rms > kMaxReprojectionErrorPx) {
    std::ostringstream msg;
    msg << "camera calibration reprojection error is " << rms << " px (above " << kMaxReprojectionErrorPx
        << " px): the board spec probably does not match the photos (columns x rows, square and marker sizes)";
    throw ProcessError(msg.str());
  }
  return result;
}

Camera read_camera(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "", "no such camera file");
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw InputError(path, "", std::string("not an OpenCV YAML/XML file: ") + e.what());
  }
  if (!fs.isOpened()) throw InputError(path, "", "not an OpenCV YAML/XML file");
  Camera cam;
  cv::Mat K, dist;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> dist;
  fs["image_width"] >> cam.width;
  fs["image_height"] >> cam.height;
  if (K.rows != 3 || K.cols != 3) throw InputError(path, "key camera_matrix", "missing or not 3x3");
  K.convertTo(K, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) cam.K(r, c) = K.at<double>(r, c);
  if (!cam.K.allFinite() || !(cam.K(0, 0) > 0) || !(cam.K(1, 1) > 0)) throw InputError(path, "key camera_matrix", "focal lengths must be positive and finite");
  if (!dist.empty()) {
    dist.convertTo(dist, CV_64F);
    for (int i = 0; i < static_cast<int>(dist.total()); ++i) cam.distortion.push_back(dist.at<double>(i));
  }
  for (double d : cam.distortion)
    if (!std::isfinite(d)) throw InputError(path, "key distortion_coefficients", "must be finite");
  if (!fs["avg_reprojection_error"].empty()) fs["avg_reprojection_error"] >> cam.reprojection_error_px;
  return cam;
}

void write_camera(const std::string& path, const Camera& cam) {
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << cam.width << "image_height" << cam.height;
  cv::Mat K(3, 3, CV_64F), dist(1, static_cast<int>(cam.distortion.size()), CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = cam.K(r, c);
  for (std::size_t i = 0; i < cam.distortion.size(); ++i) dist.at<double>(static_cast<int>(i)) = cam.distortion[i];
  fs << "camera_matrix" << K << "distortion_coefficients" << dist << "avg_reprojection_error" << cam.reprojection_error_px;
  write_file_atomic(path, fs.releaseAndGetString());
}

std::vector<Eigen::Vector2d> undistort(const std::vector<Eigen::Vector2d>& points, const Camera& cam) {
  if (points.empty()) return {};
  std::vector<cv::Point2d> in, out;
  for (const auto& p : points) in.emplace_back(p.x(), p.y());
  cv::Mat K(3, 3, CV_64F), dist(1, static_cast<int>(cam.distortion.size()), CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = cam.K(r, c);
  for (std::size_t i = 0; i < cam.distortion.size(); ++i) dist.at<double>(static_cast<int>(i)) = cam.distortion[i];
  cv::undistortPoints(in, out, K, dist, cv::noArray(), K);
  std::vector<Eigen::Vector2d> result;
  for (const auto& p : out) result.emplace_back(p.x, p.y);
  return result;
}

}  // namespace arthro::imaging
