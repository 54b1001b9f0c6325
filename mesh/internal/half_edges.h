#pragma once
// A triangle mesh's half-edges sorted by edge, shared by the topology report and the repair's
// orientation pass (mesh/topology.cpp).
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::mesh::internal {

struct HalfEdge {
  int lo, hi;             // sorted endpoints
  int face : 31;
  unsigned forward : 1;   // traversed lo -> hi by its face
};
static_assert(sizeof(HalfEdge) == 12, "three words: a million faces' half-edges in 38 MB");

/// Every edge of every face that joins two different vertices, sorted by (lo, hi, face): the
/// faces of one edge are adjacent. Linear time.
std::vector<HalfEdge> sorted_half_edges(const TriMesh& mesh);

}  // namespace arthro::mesh::internal
