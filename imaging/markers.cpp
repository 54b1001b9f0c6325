#include "imaging/markers.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/units.h"
#include "imaging/internal/image_io.h"

namespace arthro::imaging {

namespace {

cv::Mat read_image(const std::string& path) { return internal::read_image(path, internal::Pixels::colour); }

// Membership of each pixel in the marker colour, 0-255 (hard threshold, then used as weights).
cv::Mat colour_mask(const cv::Mat& bgr, const MarkerConfig& c) {
  cv::Mat hsv, mask;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  switch (c.colour) {
    case MarkerColour::green: cv::inRange(hsv, cv::Scalar(35, 80, 50), cv::Scalar(85, 255, 255), mask); break;
    case MarkerColour::blue: cv::inRange(hsv, cv::Scalar(95, 80, 50), cv::Scalar(130, 255, 255), mask); break;
    case MarkerColour::red: {
      cv::Mat a, b;
      cv::inRange(hsv, cv::Scalar(0, 100, 60), cv::Scalar(8, 255, 255), a);
      cv::inRange(hsv, cv::Scalar(172, 100, 60), cv::Scalar(180, 255, 255), b);
      mask = a | b;
      break;
    }
    case MarkerColour::bright: cv::inRange(hsv, cv::Scalar(0, 0, 235), cv::Scalar(180, 60, 255), mask); break;
    case MarkerColour::custom:
      cv::inRange(hsv, cv::Scalar(c.hsv_lo.x(), c.hsv_lo.y(), c.hsv_lo.z()), cv::Scalar(c.hsv_hi.x(), c.hsv_hi.y(), c.hsv_hi.z()), mask);
      break;
  }
  // Open (remove speckle) then close (fill glints) with a small disc.
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3));
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, k);
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, k);
  return mask;
}

}  // namespace

Eigen::Vector2i image_size(const std::string& path) {
  const cv::Mat img = read_image(path);
  return {img.cols, img.rows};
}

MarkerColour parse_marker_colour(const std::string& name) {
  if (name == "green") return MarkerColour::green;
  if (name == "red") return MarkerColour::red;
  if (name == "blue") return MarkerColour::blue;
  if (name == "bright") return MarkerColour::bright;
  throw InputError("--marker-colour " + name + ": must be green, red, blue or bright");
}

Detection detect_markers(const std::string& path, const MarkerConfig& config) {
  const cv::Mat img = read_image(path);
  Detection d;
  d.width = img.cols;
  d.height = img.rows;
  const cv::Mat mask = colour_mask(img, config);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  for (const auto& contour : contours) {
    const double area = cv::contourArea(contour), perimeter = cv::arcLength(contour, true);
    if (area <= 0 || perimeter <= 0) continue;
    Blob b;
    b.diameter_px = 2 * std::sqrt(area / kPi);
    b.circularity = 4 * kPi * area / (perimeter * perimeter);
    cv::Rect box = cv::boundingRect(contour);
    box.x = std::max(0, box.x - 3), box.y = std::max(0, box.y - 3);
    box.width = std::min(img.cols - box.x, box.width + 6), box.height = std::min(img.rows - box.y, box.height + 6);
    // Only this blob's pixels: its filled contour, dilated to include the ramp.
    cv::Mat own = cv::Mat::zeros(box.size(), CV_8U);
    cv::drawContours(own, std::vector<std::vector<cv::Point>>{contour}, 0, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0, -box.tl());
    cv::dilate(own, own, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
    // The blob's edge pixels are partly marker: weight the centroid by the blurred mask (blurred
    // in this blob's box only), which turns the binary edge into a sub-pixel ramp.
    cv::Mat blurred, w;
    cv::GaussianBlur(mask(box), blurred, cv::Size(5, 5), 1.0, 1.0, cv::BORDER_REPLICATE);
    blurred.copyTo(w, own);
    const cv::Moments m = cv::moments(w, false);
    if (m.m00 <= 0) continue;
    b.centre_px = Eigen::Vector2d(box.x + m.m10 / m.m00, box.y + m.m01 / m.m00);
    // Polygon perimeters of small digital discs run long; allow for it below 15 px.
    const double min_circ = config.min_circularity * (b.diameter_px < 15 ? 0.85 : 1.0);
    const bool ok = b.diameter_px >= config.min_diameter_px && b.diameter_px <= config.max_diameter_px && b.circularity >= min_circ;
    (ok ? d.markers : d.rejected).push_back(b);
  }
  auto larger = [](const Blob& a, const Blob& b) {
    if (a.diameter_px != b.diameter_px) return a.diameter_px > b.diameter_px;
    return a.centre_px.x() != b.centre_px.x() ? a.centre_px.x() < b.centre_px.x() : a.centre_px.y() < b.centre_px.y();
  };
  std::sort(d.markers.begin(), d.markers.end(), larger);
  std::sort(d.rejected.begin(), d.rejected.end(), larger);
  return d;
}

void write_annotated(const std::string& path, const std::string& out_path, const Detection& d, const std::vector<Eigen::Vector2d>& triangle) {
  cv::Mat img = read_image(path);
  const int thick = std::max(2, img.cols / 600);
  auto pt = [](const Eigen::Vector2d& p) { return cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))); };
  if (triangle.size() == 3)
    for (int i = 0; i < 3; ++i) cv::line(img, pt(triangle[i]), pt(triangle[(i + 1) % 3]), cv::Scalar(255, 255, 0), thick, cv::LINE_AA);
  for (const auto& b : d.rejected) cv::circle(img, pt(b.centre_px), static_cast<int>(b.diameter_px / 2 + 4), cv::Scalar(0, 0, 255), thick, cv::LINE_AA);
  for (std::size_t i = 0; i < d.markers.size(); ++i) {
    const Blob& b = d.markers[i];
    cv::circle(img, pt(b.centre_px), static_cast<int>(b.diameter_px / 2 + 4), cv::Scalar(0, 255, 0), thick, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < triangle.size(); ++i)
    cv::putText(img, std::to_string(i + 1), pt(triangle[i]) + cv::Point(12, -12), cv::FONT_HERSHEY_SIMPLEX, 0.6 * thick, cv::Scalar(255, 255, 0), thick);
  write_file_atomic(out_path, internal::encode_image(img, out_path));
}

}  // namespace arthro::imaging
