#pragma once
// The marker triangle of the image-based laxity method (thesis chapter 6): three skin markers,
// lateral epicondyle (1), medial epicondyle (2) and ulnar styloid or olecranon apex (3).
// Pure geometry in pixels; no image here.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace arthro::imaging {

using Markers = std::array<Eigen::Vector2d, 3>;  ///< image points [px], x right, y down

struct TriangleMeasure {
  std::array<double, 3> sides_px{};    ///< side opposite marker i
  std::array<double, 3> angles_deg{};  ///< interior angle at marker i (law of cosines)
  double area_px2 = 0.0;
};

/// Sides, angles and area. InputError (naming `what`) when the markers are (nearly) collinear
/// or coincide: no triangle to measure.
TriangleMeasure measure_triangle(const Markers& m, const std::string& what);

/// Which epicondyle is lateral, seen in the image with the forearm (marker 3) pointing down.
enum class LateralSide { left, right };

/// Orders three detected points by the protocol's anatomical rule: marker 3 is the one opposite
/// the shortest side (the epicondyles are close together, the styloid far); of the other two,
/// marker 1 (lateral) is on `lateral` when marker 3 is below them.
Markers order_markers(const std::vector<Eigen::Vector2d>& points, LateralSide lateral);

struct Laxity {
  Markers before, after;
  TriangleMeasure before_measure, after_measure;
  std::array<double, 3> distortion_deg{};  ///< angle after - angle before, per marker
  double alpha_distortion_deg = 0.0;       ///< at marker 2 (the source's alpha)
  double area_change_percent = 0.0;        ///< area(before) / area(after) * 100 - 100 (the source's definition)
};

Laxity laxity(const Markers& before, const Markers& after);

/// "x,y;x,y;x,y" -> markers in the given order. InputError naming `what` otherwise.
Markers parse_markers(const std::string& text, const std::string& what);

}  // namespace arthro::imaging
