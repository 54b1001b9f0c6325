#pragma once
// Wall thickness of a closed mesh, measured the way printability checkers do: from each face,
// the distance along the inward normal to the opposite surface.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::mesh {

struct WallThickness {
  /// #F thickness [m] per face: the distance from the face centroid along its inward normal to
  /// the first other face hit; infinity when the ray leaves the mesh (open or inside-out parts)
  /// and for degenerate faces.
  std::vector<double> per_face_m;
  double min_m = std::numeric_limits<double>::infinity();  ///< thinnest finite face
  Eigen::Index min_face = -1;                              ///< face where it is (-1: none)
  std::int64_t rays_escaped = 0;                           ///< faces whose ray hit nothing
};

/// Thickness of every face of `mesh` (outward-oriented, closed). Uses all cores; the result does
/// not depend on the thread count. O(#F log #F).
WallThickness wall_thickness(const TriMesh& mesh);

/// A connected patch of faces thinner than a bound.
struct ThinRegion {
  std::int64_t faces = 0;
  double area_m2 = 0;
  double min_thickness_m = 0;
  Eigen::Vector3d p_thinnest_m = Eigen::Vector3d::Zero();  ///< centroid of its thinnest face
};

/// Patches (faces sharing a vertex) of faces with thickness below `bound_m`, thinnest first.
std::vector<ThinRegion> thin_regions(const TriMesh& mesh, const WallThickness& thickness, double bound_m);

}  // namespace arthro::mesh
