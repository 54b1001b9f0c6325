// The parallel self-intersection count, in a translation unit of its own: it is the only code
// built with CGAL_LINKED_WITH_TBB (mesh/CMakeLists.txt), so every other CGAL algorithm here
// (Poisson, Delaunay, the point-set processing) stays sequential and deterministic.
#include <CGAL/Polygon_mesh_processing/self_intersections.h>

#include "mesh/internal/cgal_mesh.h"

namespace arthro::mesh::internal {

std::int64_t count_self_intersections(const SurfaceMesh& mesh) {
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  // On the 1 M-face benchmark mesh, 2 cores: 3.9 s parallel against 5.5 s sequential.
  CGAL::Polygon_mesh_processing::self_intersections<CGAL::Parallel_if_available_tag>(mesh, std::back_inserter(pairs));
  return static_cast<std::int64_t>(pairs.size());
}

}  // namespace arthro::mesh::internal
