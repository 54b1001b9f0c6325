#pragma once
// The self-intersection counts of mesh/internal/self_intersections.cpp on a TriMesh, without
// CGAL's headers: the tests compare our count with CGAL's through it.
#include <cstdint>

#include "common/tri_mesh.h"

namespace arthro::mesh::internal {

/// Face pairs that intersect other than by sharing a vertex or an edge (by vertex index), plus
/// one per degenerate face; exact, on all cores.
std::int64_t count_self_intersections(const TriMesh& mesh);

/// The same count by CGAL's Polygon_mesh_processing::self_intersections on the mesh as a
/// Surface_mesh (slower; the reference for tests).
std::int64_t count_self_intersections_cgal(const TriMesh& mesh);

}  // namespace arthro::mesh::internal
