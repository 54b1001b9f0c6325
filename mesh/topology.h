#pragma once
// Combinatorial checks on a TriMesh: what makes a mesh a closed, oriented 2-manifold.
#include <cstdint>
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::mesh {

struct Topology {
  std::int64_t boundary_edges = 0;        ///< edges with one face
  std::int64_t non_manifold_edges = 0;    ///< edges with three or more faces
  std::int64_t non_manifold_vertices = 0; ///< vertices whose faces form more than one fan
  std::int64_t inconsistent_edges = 0;    ///< two-face edges traversed the same way by both
  std::int64_t degenerate_faces = 0;      ///< faces repeating a vertex index
  std::int64_t isolated_vertices = 0;     ///< vertices used by no face
  std::int64_t components = 0;            ///< edge-connected face components

  /// Closed, oriented 2-manifold: every edge shared by exactly two consistently oriented faces
  /// and every vertex a single fan.
  bool closed_manifold() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0 &&
           inconsistent_edges == 0 && degenerate_faces == 0;
  }
};

/// Counts the defects above. O(#F log #F).
Topology topology(const TriMesh& mesh);

/// Component id (0-based, ordered by first face) of every face; faces are connected when they
/// share an edge. Returns #F ids; `count` receives the number of components.
std::vector<int> face_components(const TriMesh& mesh, int* count = nullptr);

/// Signed volume [m^3] (positive for an outward-oriented closed mesh) and area [m^2].
double signed_volume(const TriMesh& mesh);
double surface_area(const TriMesh& mesh);

/// The mesh without isolated vertices, indices renumbered in order of first use.
TriMesh remove_unreferenced_vertices(const TriMesh& mesh);

/// The same surface in a canonical order: vertices sorted by position (x, then y, then z), each
/// face rotated to start at its smallest index (orientation kept), faces sorted. Algorithms
/// whose output order follows memory addresses (CGAL's surface mesher) give the same bytes
/// this way whatever the heap layout.
TriMesh canonical_order(const TriMesh& mesh);

}  // namespace arthro::mesh
