#include "sim/wrap_geometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.h"
#include "common/units.h"

namespace arthro::sim {

double WrapGeometry::analytic_length() const {
  if (cylinder) {
    const Eigen::Vector2d a2 = a.head<2>(), b2 = b.head<2>();
    const double da = a2.norm(), db = b2.norm();
    double span = std::atan2(a2.y(), a2.x()) - std::atan2(b2.y(), b2.x());  // counter-clockwise from b to a, over +y
    if (span < 0) span += 2 * kPi;
    const double phi = span - std::acos(rho / da) - std::acos(rho / db);
    if (phi <= 0) return (a - b).norm();
    const double H = std::sqrt(da * da - rho * rho) + rho * phi + std::sqrt(db * db - rho * rho);
    return std::hypot(H, a.z() - b.z());
  }
  const double da = a.norm(), db = b.norm();
  const double phi = std::acos(std::clamp(a.dot(b) / (da * db), -1.0, 1.0)) - std::acos(rho / da) - std::acos(rho / db);
  if (phi <= 0) return (a - b).norm();
  return std::sqrt(da * da - rho * rho) + rho * phi + std::sqrt(db * db - rho * rho);
}

double WrapGeometry::distance_to_centre(const Eigen::Vector3d& p) const { return cylinder ? p.head<2>().norm() : p.norm(); }

bool WrapGeometry::in_wrap(const Eigen::Vector3d& p) const {
  if (cylinder) {
    // Angles counter-clockwise from b's tangent point; the arc ends at a's.
    auto angle = [](const Eigen::Vector3d& q) { return std::atan2(q.y(), q.x()); };
    auto ccw = [](double from, double to) { return std::fmod(std::fmod(to - from, 2 * kPi) + 2 * kPi, 2 * kPi); };
    const double tb = angle(b) + std::acos(rho / b.head<2>().norm());
    const double ta = angle(a) - std::acos(rho / a.head<2>().norm());
    return ccw(tb, angle(p)) < ccw(tb, ta);
  }
  const Eigen::Vector3d n = a.cross(b).normalized();
  const Eigen::Vector3d q = p - n * n.dot(p);
  const double ang_a = std::acos(std::clamp(a.normalized().dot(q.normalized()), -1.0, 1.0));
  const double ang_b = std::acos(std::clamp(b.normalized().dot(q.normalized()), -1.0, 1.0));
  return ang_a > std::acos(rho / a.norm()) && ang_b > std::acos(rho / b.norm());
}

WrapGeometry wrap_geometry(bool cylinder, double radius_m, double node_radius_m, double span_m, double offset_m, double rise_m) {
  WrapGeometry g;
  g.cylinder = cylinder;
  g.rho = radius_m + node_radius_m;
  g.a = Eigen::Vector3d(-span_m / 2, offset_m, -rise_m / 2);
  g.b = Eigen::Vector3d(span_m / 2, offset_m, rise_m / 2);
  if (g.distance_to_centre(g.a) <= g.rho * 1.01 || g.distance_to_centre(g.b) <= g.rho * 1.01) {
    std::ostringstream msg;
    msg << "--set span_mm/offset_mm/radius_mm: the end points must lie outside the obstacle (radius + node radius = " << g.rho * 1e3 << " mm)";
    throw InputError(msg.str());
  }
  if (g.analytic_length() <= (g.a - g.b).norm() * (1 + 1e-9))
    throw InputError("--set span_mm/offset_mm/radius_mm: the straight line between the end points misses the obstacle, so there is nothing to wrap");
  return g;
}

std::vector<Metric> wrap_metrics(const WrapGeometry& g, const std::string& label, int nodes, const std::string& noun, double length_m, const std::vector<Eigen::Vector3d>& nodes_W,
                                 double node_radius_m, double tolerance) {
  const double L = g.analytic_length();
  Metric length = compare_metric("path_length_mm", label, length_m * 1e3, L * 1e3, tolerance, 0.0,
                                 g.cylinder ? "analytic: helix on the cylinder of radius + node radius, unrolled" : "analytic: great circle on the sphere of radius + node radius");
  if (nodes < 10) length.informational = true, length.pass = true, length.note += "; informational below 10 " + noun;
  double off_surface = 0;
  int on = 0;
  for (const Eigen::Vector3d& x : nodes_W)
    if (g.in_wrap(x)) off_surface = std::max(off_surface, std::abs(g.distance_to_centre(x) - g.rho)), ++on;
  Metric surface = compare_metric("wrapped_nodes_off_surface_mm", label, off_surface * 1e3, 0.0, 0.1, node_radius_m * 1e3,
                                  "largest |distance to surface| of the " + std::to_string(on) + " nodes in the wrap arc, relative to the node radius");
  return {length, surface};
}

}  // namespace arthro::sim
