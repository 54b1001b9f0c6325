#pragma once
// Per-vertex normals and areas of a triangle mesh.
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::mesh {

/// Unit vertex normals, the area-weighted mean of the incident face normals (#V by 3; a zero
/// row for a vertex with no faces of non-zero area). Faces wound counter-clockwise seen from
/// outside give outward normals.
Eigen::MatrixX3d vertex_normals(const TriMesh& mesh);

/// The area each vertex stands for [m^2]: a third of each incident face's (#V values).
std::vector<double> vertex_areas(const TriMesh& mesh);

}  // namespace arthro::mesh
