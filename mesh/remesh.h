#pragma once
// Isotropic remeshing: near-equilateral triangles of one target edge length.
#include "common/progress.h"
#include "common/tri_mesh.h"

namespace arthro::mesh {

struct RemeshConfig {
  /// Target edge length [m]; 0 disables remeshing.
  double edge_length_m = 0.0;
  int iterations = 3;

  template <class Visitor>
  void visit(Visitor& v) {
    v.length("edge_length_mm", edge_length_m, "isotropic remeshing target edge length (0 = off)", 0.0, 1e3);
    v("iterations", iterations, "isotropic remeshing iterations", 1, 100);
  }
};

/// CGAL isotropic remeshing (split, collapse, flip, tangential relaxation, projection back on
/// the input surface). Returns the input unchanged when edge_length_m is 0.
TriMesh remesh(const TriMesh& mesh, const RemeshConfig& config, Progress& progress);

}  // namespace arthro::mesh
