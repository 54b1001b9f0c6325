#pragma once
// Mesh quality and distance metrics (the numbers of `arthro metrics` and the reports).
#include <cstdint>
#include <vector>

#include "common/tri_mesh.h"
#include "mesh/topology.h"

namespace arthro::mesh {

struct MeshMetrics {
  std::int64_t faces = 0;
  std::int64_t vertices = 0;
  Topology topology;
  std::int64_t self_intersections = 0;  ///< pairs of faces that intersect (not as neighbours)
  double volume_m3 = 0.0;               ///< signed: positive for outward orientation
  double area_m2 = 0.0;
  double min_angle_rad = 0.0;           ///< smallest triangle angle
  double max_aspect_ratio = 0.0;        ///< longest edge / (2 sqrt(3) inradius): 1 = equilateral
  double mean_aspect_ratio = 0.0;
  Eigen::Vector3d bbox_min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max_m = Eigen::Vector3d::Zero();
};

/// All of the above. `with_self_intersections` false skips the (costliest) self-intersection
/// test and leaves `self_intersections` 0: for callers that already know the count.
MeshMetrics mesh_metrics(const TriMesh& mesh, bool with_self_intersections = true);

/// Face pairs of `mesh` that intersect other than by sharing a vertex or an edge. Uses all cores.
std::int64_t count_self_intersections(const TriMesh& mesh);

struct DistanceStats {
  double mean_m = 0.0;
  double p99_m = 0.0;
  double max_m = 0.0;
  std::int64_t samples = 0;
};

DistanceStats distance_stats(std::vector<double> distances);

/// Unsigned distance from each point to the surface of `mesh` [m].
std::vector<double> point_to_mesh_distances(const Eigen::MatrixX3d& points, const TriMesh& mesh);

/// Signed distance from each point to the closed, outward-oriented `mesh` [m]: negative inside.
std::vector<double> signed_distances(const Eigen::MatrixX3d& points, const TriMesh& mesh);

/// `n` points spread uniformly by area over the surface, from a seeded generator.
Eigen::MatrixX3d sample_surface(const TriMesh& mesh, int n, std::uint64_t seed);

struct SymmetricDistance {
  DistanceStats forward;   ///< samples of the first mesh to the second
  DistanceStats backward;  ///< samples of the second to the first
  DistanceStats both;      ///< pooled; its max is the symmetric Hausdorff distance
};

/// Sampled symmetric surface distance between two meshes (`samples` points on each, plus
/// every vertex).
SymmetricDistance mesh_to_mesh_distance(const TriMesh& a, const TriMesh& b, int samples = 200000, std::uint64_t seed = 1);

}  // namespace arthro::mesh
