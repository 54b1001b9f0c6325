#pragma once
// "Sandpaper": Taubin lambda|mu smoothing with the enclosed volume restored exactly.
#include "common/progress.h"
#include "common/tri_mesh.h"

namespace arthro::mesh {

struct SmoothConfig {
  /// Taubin iterations (each one lambda step and one mu step); 0 leaves the mesh as it is.
  int iterations = 0;
  double lambda = 0.5;
  /// Negative and slightly larger in magnitude than lambda: the pass-band (Taubin 1995).
  double mu = -0.53;
  /// Offset every vertex along its normal afterwards so the enclosed volume is unchanged.
  bool keep_volume = true;

  template <class Visitor>
  void visit(Visitor& v) {
    v("iterations", iterations, "Taubin smoothing iterations (0 = off)", 0, 10000);
    v("lambda", lambda, "Taubin shrinking weight", 0.01, 1.0);
    v("mu", mu, "Taubin inflating weight (negative, |mu| > lambda)", -1.0, -0.01);
    v("keep_volume", keep_volume, "restore the enclosed volume after smoothing");
  }
};

/// Smooths with the umbrella Laplacian in Taubin's lambda|mu scheme, which removes noise
/// without the shrinking of plain Laplacian smoothing; with `keep_volume`, a uniform offset
/// along the vertex normals restores the volume of a closed mesh to within 1e-9 relative.
/// Connectivity is unchanged.
TriMesh smooth(const TriMesh& mesh, const SmoothConfig& config, Progress& progress);

}  // namespace arthro::mesh
