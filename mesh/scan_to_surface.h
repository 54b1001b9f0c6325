#pragma once
// The whole scan-to-surface chain: clean, reconstruct, repair, smooth, remesh, decimate.
#include <cstdint>
#include <map>
#include <string>

#include "common/progress.h"
#include "common/tri_mesh.h"
#include "mesh/cleanup.h"
#include "mesh/decimate.h"
#include "mesh/metrics.h"
#include "mesh/reconstruct.h"
#include "mesh/remesh.h"
#include "mesh/repair.h"
#include "mesh/smooth.h"

namespace arthro::mesh {

struct ScanToSurfaceConfig {
  CleanupConfig cleanup;
  ReconstructConfig reconstruct;
  RepairConfig repair;
  SmoothConfig smooth;
  RemeshConfig remesh;
  DecimateConfig decimate;

  template <class Visitor>
  void visit(Visitor& v) {
    v.section("cleanup", cleanup, "point cloud cleanup");
    v.section("reconstruct", reconstruct, "surface reconstruction");
    v.section("repair", repair, "mesh repair");
    v.section("smooth", smooth, "volume-keeping smoothing");
    v.section("remesh", remesh, "isotropic remeshing");
    v.section("decimate", decimate, "decimation with a region of interest");
  }
};

struct ScanToSurfaceResult {
  TriMesh mesh;
  PointCloud cleaned;          ///< the scan after cleanup, with normals
  CleanupReport cleanup;
  std::map<std::string, std::int64_t> fixes;  ///< every repair made, summed over the chain
  MeshMetrics metrics;
  DistanceStats scan_to_mesh;  ///< cleaned scan points to the output surface
};

/// Runs the chain. The result is a closed 2-manifold without self-intersections, or the call
/// throws ProcessError saying which step could not get there and what to change (among others:
/// fewer cleaned scan points than half the face target, the vertices the surface would need).
/// Deterministic from one process to the next (`arthro reconstruct` run twice writes the same
/// bytes). A second call in the same process may differ slightly: CGAL's surface mesher breaks
/// ties by handle address, and addresses depend on earlier allocations.
ScanToSurfaceResult scan_to_surface(const PointCloud& scan, const ScanToSurfaceConfig& config, Progress& progress);

}  // namespace arthro::mesh
