#pragma once
// The wrapping scenes' geometry (`arthro validate` wrap-cylinder and wrap-sphere, in both joint
// models): a tissue between two fixed end points over a cylinder (axis z) or a sphere centred
// at the origin, and its shortest path over the obstacle offset by the node radius.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/validation.h"

namespace arthro::sim {

struct WrapGeometry {
  Eigen::Vector3d a, b;  ///< fixed end points [m], obstacle centred at the origin, axis z
  double rho;            ///< obstacle radius + node radius: where node centres run
  bool cylinder;

  /// Shortest path from a to b over the obstacle offset by the node radius.
  double analytic_length() const;
  double distance_to_centre(const Eigen::Vector3d& p) const;
  /// True when p lies where the analytic path touches the obstacle (between the tangent points).
  bool in_wrap(const Eigen::Vector3d& p) const;
};

/// The scenes' end points a = (-span/2, offset, -rise/2), b = (span/2, offset, rise/2) [m].
/// InputError (naming the --set keys) when an end point is inside the obstacle or the straight
/// line between them misses it (nothing to wrap).
WrapGeometry wrap_geometry(bool cylinder, double radius_m, double node_radius_m, double span_m, double offset_m, double rise_m);

/// The scenes' metrics for a chain of `nodes` nodes at rest: its length against the analytic
/// path (informational below 10 nodes, too coarse to hold to the tolerance; the note calls
/// them `noun`) and the largest
/// distance of a node in the wrap arc from the surface it runs on, relative to the node radius.
std::vector<Metric> wrap_metrics(const WrapGeometry& g, const std::string& label, int nodes, const std::string& noun, double length_m, const std::vector<Eigen::Vector3d>& nodes_W,
                                 double node_radius_m, double tolerance);

}  // namespace arthro::sim
