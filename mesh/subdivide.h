#pragma once
// Loop subdivision: a smooth dense surface from a coarse closed mesh.
#include "common/tri_mesh.h"

namespace arthro::mesh {

/// Applies `levels` rounds of Loop subdivision (each multiplies the faces by four). The limit
/// surface is C2 almost everywhere, and the mesh shrinks slightly towards it. Throws InputError
/// for a mesh that is not a closed 2-manifold or a negative level count.
TriMesh subdivide_loop(const TriMesh& mesh, int levels);

}  // namespace arthro::mesh
