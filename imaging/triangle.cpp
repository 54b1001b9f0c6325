#include "imaging/triangle.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.h"
#include "common/units.h"

namespace arthro::imaging {

TriangleMeasure measure_triangle(const Markers& m, const std::string& what) {
  TriangleMeasure t;
  for (int i = 0; i < 3; ++i) {
    if (!m[i].allFinite()) throw InputError(what + ": marker " + std::to_string(i + 1) + " is not a finite point");
    t.sides_px[i] = (m[(i + 1) % 3] - m[(i + 2) % 3]).norm();
  }
  const Eigen::Vector2d u = m[1] - m[0], v = m[2] - m[0];
  t.area_px2 = 0.5 * std::abs(u.x() * v.y() - u.y() * v.x());
  const double longest = *std::max_element(t.sides_px.begin(), t.sides_px.end());
  // Height over the longest side below 1 % of it: the angles are meaningless.
  if (!(longest > 0) || 2 * t.area_px2 / longest < 0.01 * longest) {
    std::ostringstream msg;
    msg << what << ": the three markers are (nearly) on one line (area " << t.area_px2 << " px^2); no triangle to measure";
    throw InputError(msg.str());
  }
  for (int i = 0; i < 3; ++i) {
    const double a = t.sides_px[i], b = t.sides_px[(i + 1) % 3], c = t.sides_px[(i + 2) % 3];
    t.angles_deg[i] = std::acos(std::clamp((b * b + c * c - a * a) / (2 * b * c), -1.0, 1.0)) / kDegToRad;
  }
  return t;
}

Markers order_markers(const std::vector<Eigen::Vector2d>& p, LateralSide lateral) {
  if (p.size() != 3) throw InputError("expected 3 markers, got " + std::to_string(p.size()));
  // Marker 3: opposite the shortest side.
  int far = 0;
  double shortest = 1e300;
  for (int i = 0; i < 3; ++i) {
    const double side = (p[(i + 1) % 3] - p[(i + 2) % 3]).norm();
    if (side < shortest) shortest = side, far = i;
  }
  const Eigen::Vector2d s = p[far], a = p[(far + 1) % 3], b = p[(far + 2) % 3];
  // Looking from the epicondyles' midpoint down to the styloid: with y down, the image's "left"
  // of that direction d is the side of the 2D cross product sign below.
  const Eigen::Vector2d d = s - 0.5 * (a + b);
  auto cross = [](const Eigen::Vector2d& x, const Eigen::Vector2d& y) { return x.x() * y.y() - x.y() * y.x(); };
  // For d pointing down (0, 1), a point on the viewer's left (x < 0) has cross(d, q) > 0.
  const bool a_left = cross(d, a - 0.5 * (a + b)) > 0;
  const bool a_lateral = (lateral == LateralSide::left) == a_left;
  return a_lateral ? Markers{a, b, s} : Markers{b, a, s};
}

Laxity laxity(const Markers& before, const Markers& after) {
  Laxity l;
  l.before = before;
  l.after = after;
  l.before_measure = measure_triangle(before, "before image");
  l.after_measure = measure_triangle(after, "after image");
  for (int i = 0; i < 3; ++i) l.distortion_deg[i] = l.after_measure.angles_deg[i] - l.before_measure.angles_deg[i];
  l.alpha_distortion_deg = l.distortion_deg[1];
  l.area_change_percent = l.before_measure.area_px2 / l.after_measure.area_px2 * 100.0 - 100.0;
  return l;
}

Markers parse_markers(const std::string& text, const std::string& what) {
  Markers m;
  std::size_t pos = 0;
  for (int i = 0; i < 3; ++i) {
    const auto end = text.find(';', pos);
    if ((end == std::string::npos) != (i == 2)) throw InputError(what + ": '" + text + "' must be three points \"x,y;x,y;x,y\"");
    const std::string item = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    const auto comma = item.find(',');
    if (comma == std::string::npos) throw InputError(what + ": point '" + item + "' must be \"x,y\"");
    const std::string xs = item.substr(0, comma), ys = item.substr(comma + 1);
    char* e1 = nullptr;
    char* e2 = nullptr;
    const double x = std::strtod(xs.c_str(), &e1), y = std::strtod(ys.c_str(), &e2);
    if (xs.empty() || ys.empty() || *e1 != '\0' || *e2 != '\0' || !std::isfinite(x) || !std::isfinite(y))
      throw InputError(what + ": point '" + item + "' is not two finite numbers");
    m[i] = Eigen::Vector2d(x, y);
    pos = end + 1;
  }
  return m;
}

}  // namespace arthro::imaging
