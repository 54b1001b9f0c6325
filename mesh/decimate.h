#pragma once
// Decimation that keeps a region of interest (the articular surface) denser than the rest.
#include <optional>
#include <vector>

#include "common/progress.h"
#include "common/tri_mesh.h"

namespace arthro::mesh {

struct Sphere {
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};

struct Box {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
};

/// Where the mesh must stay dense: inside any sphere or box, or within a distance of another
/// mesh (the opposing bone's articular surface).
struct RegionOfInterest {
  std::vector<Sphere> spheres;
  std::vector<Box> boxes;
  std::optional<TriMesh> near_mesh;
  double near_distance_m = 0.0;

  bool empty() const { return spheres.empty() && boxes.empty() && !near_mesh; }
};

/// Which edge-collapse cost and placement decide the order of collapses.
enum class DecimateCost {
  /// Lindstrom-Turk: volume- and shape-preserving placement; at the same face budget the more
  /// accurate of the two on the bone scans (docs/benchmarks.md).
  lindstrom_turk,
  /// Garland-Heckbert plane quadrics: the cost is the squared distance to the faces' planes, so
  /// max_error_m bounds it; what the joint builder's contact meshes use.
  garland_heckbert,
};

struct DecimateConfig {
  DecimateCost cost = DecimateCost::lindstrom_turk;
  /// Stop when the mesh has at most this many faces (0: no face target).
  int target_faces = 7000;
  /// Stop before any collapse whose quadric error exceeds this distance [m] (0: no bound;
  /// garland_heckbert only, whose cost is a distance).
  double max_error_m = 0.0;
  /// Collapse costs inside the region of interest are multiplied by this, so the region keeps
  /// its detail: 100 means the region's error is about 10x smaller than elsewhere.
  double roi_weight = 100.0;
  RegionOfInterest roi;

  template <class Visitor>
  void visit(Visitor& v) {
    v.choice("cost", cost, {{"lindstrom_turk", DecimateCost::lindstrom_turk}, {"garland_heckbert", DecimateCost::garland_heckbert}},
             "edge-collapse cost: lindstrom_turk (the more accurate) or garland_heckbert (plane quadrics; needed for max_error_mm)");
    v("target_faces", target_faces, "stop at this many faces (0 = no face target; with max_error_mm 0 too, no decimation)", 0, 100000000);
    v.length("max_error_mm", max_error_m, "stop before a collapse would move the surface more than this (0 = no bound)", 0.0, 1e3);
    v("roi_weight", roi_weight, "collapse-cost multiplier inside the region of interest", 1.0, 1e8);
  }
};

struct DecimateResult {
  TriMesh mesh;
  int roi_faces_before = 0;  ///< faces with a vertex in the region, before and after
  int roi_faces_after = 0;
};

/// Edge collapse (config.cost: Lindstrom-Turk or Garland-Heckbert) with bounded normal change
/// (no flipped faces), weighted by the region of interest. Keeps a closed 2-manifold closed: collapses that would
/// break the topology are refused by the link condition. With target_faces and max_error_m
/// both 0 decimation is off and the mesh comes back unchanged. Throws InputError for a mesh
/// that is not a closed manifold or negative targets.
DecimateResult decimate(const TriMesh& mesh, const DecimateConfig& config, Progress& progress);

/// True for each vertex of `mesh` that lies in the region of interest.
std::vector<bool> in_region(const Eigen::MatrixX3d& points, const RegionOfInterest& roi);

}  // namespace arthro::mesh
