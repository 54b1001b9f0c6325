#pragma once
// Boolean operations on closed solids (CGAL corefinement; implemented beside the repair's
// union of overlapping shells so corefinement is instantiated in one translation unit).
#include <string>

#include "common/tri_mesh.h"

namespace arthro::mesh {

enum class BooleanOp { union_, difference, intersection };

/// `a` op `b` for closed, outward-oriented, self-intersection-free meshes (same units). Throws
/// ProcessError naming `what` when an operand does not bound a volume or intersects itself, or
/// when the result cannot be represented (a non-manifold output).
TriMesh boolean(const TriMesh& a, const TriMesh& b, BooleanOp op, const std::string& what);

}  // namespace arthro::mesh
