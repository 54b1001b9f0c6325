#pragma once
// Per-vertex normals of a triangle mesh.
#include "common/tri_mesh.h"

namespace arthro::mesh {

/// Unit vertex normals, the area-weighted mean of the incident face normals (#V by 3; a zero
/// row for a vertex with no faces of non-zero area). Faces wound counter-clockwise seen from
/// outside give outward normals.
Eigen::MatrixX3d vertex_normals(const TriMesh& mesh);

}  // namespace arthro::mesh
