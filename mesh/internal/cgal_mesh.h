#pragma once
// CGAL types used inside mesh/ and conversions from and to TriMesh. Not a public header:
// include it only from mesh/*.cpp so CGAL stays out of every other translation unit.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include <vector>

#include "common/tri_mesh.h"

namespace arthro::mesh::internal {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Vector = Kernel::Vector_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;

/// Builds a Surface_mesh from a TriMesh. Meshes that are not polygon meshes as they stand
/// (non-manifold vertices or edges, inconsistent orientation) go through CGAL's polygon-soup
/// orientation, which duplicates the vertices it must; `duplicated_vertices` counts them.
SurfaceMesh to_surface_mesh(const TriMesh& mesh, std::size_t* duplicated_vertices = nullptr);
/// The same, taking the mesh: its vertex array is freed as soon as the Surface_mesh holds the
/// points, before the connectivity is built (on a million faces, 13 MB less at the peak).
SurfaceMesh to_surface_mesh(TriMesh&& mesh, std::size_t* duplicated_vertices = nullptr);

/// Compact TriMesh of a Surface_mesh (removed elements skipped, indices renumbered).
TriMesh to_tri_mesh(const SurfaceMesh& mesh);

/// Face pairs that intersect other than by sharing a vertex or an edge, plus one per degenerate
/// face (self_intersections.cpp; exact, on all cores).
std::int64_t count_self_intersections(const SurfaceMesh& mesh);

/// Reseeds CGAL's thread-local default generator, which some algorithms (the surface mesher's
/// initial points) draw from and which CGAL seeds from the clock: without this, two runs on the
/// same input give different meshes.
void seed_cgal_random(unsigned seed = 0);

}  // namespace arthro::mesh::internal
