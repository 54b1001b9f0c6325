#pragma once
// Approximate convex decomposition (HACD, from Bullet's extras) of a closed mesh: how a moving
// concave body can collide in Bullet. Public so its fidelity can be measured and inspected.
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::sim {

/// Convex hulls of mesh (same frame and units). `clusters` is the fewest hulls HACD may stop
/// at; `concavity_m` the largest concavity [m] a hull may hide. ProcessError if HACD fails.
std::vector<TriMesh> convex_decomposition(const TriMesh& mesh, int clusters, double concavity_m);

}  // namespace arthro::sim
