#include "mesh/smooth.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/error.h"
#include "mesh/normals.h"
#include "mesh/topology.h"

namespace arthro::mesh {

namespace {

std::vector<std::vector<int>> vertex_neighbors(const TriMesh& mesh) {
  std::vector<std::vector<int>> ring(static_cast<std::size_t>(mesh.num_vertices()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      ring[static_cast<std::size_t>(a)].push_back(b);
      ring[static_cast<std::size_t>(b)].push_back(a);
    }
  for (auto& r : ring) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  return ring;
}

void laplacian_step(Eigen::MatrixX3d& V, const std::vector<std::vector<int>>& ring, double weight) {
  const Eigen::MatrixX3d old = V;
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const auto& r = ring[static_cast<std::size_t>(v)];
    if (r.empty()) continue;
    Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
    for (int n : r) mean += old.row(n);
    mean /= static_cast<double>(r.size());
    V.row(v) += weight * (mean - old.row(v));
  }
}


}  // namespace

TriMesh smooth(const TriMesh& mesh, const SmoothConfig& config, Progress& progress) {
  if (config.iterations < 0) throw InputError("smooth.iterations must be >= 0, got " + std::to_string(config.iterations));
  if (!(config.mu < 0) || !(-config.mu >= config.lambda))
    throw InputError("smooth.mu must be negative with |mu| >= lambda, got lambda " + std::to_string(config.lambda) + ", mu " + std::to_string(config.mu));
  TriMesh out = mesh;
  if (config.iterations == 0) return out;
  auto step = progress.step("smooth");
  const double volume_before = signed_volume(mesh);
  const auto ring = vertex_neighbors(mesh);
  for (int i = 0; i < config.iterations; ++i) {
    laplacian_step(out.V, ring, config.lambda);
    laplacian_step(out.V, ring, config.mu);
    step.update(static_cast<double>(i + 1) / config.iterations);
  }
  if (config.keep_volume && std::abs(volume_before) > 0) {
    // dV/dt = area for a uniform normal offset t; Newton on the exact volume converges in a few
    // steps because the offset is tiny compared with the curvature radii.
    for (int it = 0; it < 8; ++it) {
      const double deficit = volume_before - signed_volume(out);
      if (std::abs(deficit) <= 1e-12 * std::abs(volume_before)) break;
      const double offset = deficit / surface_area(out);  // dV/dt = area for either orientation
      out.V += offset * vertex_normals(out);
    }
  }
  return out;
}

}  // namespace arthro::mesh
