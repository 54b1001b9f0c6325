#include "mesh/scan_sim.h"

#include <algorithm>
#include <vector>

#include "common/error.h"
#include "common/random.h"
#include "mesh/internal/area_sampler.h"
#include "mesh/topology.h"

namespace arthro::mesh {

PointCloud simulate_scan(const TriMesh& mesh, const ScanSimConfig& config) {
  if (config.points < 10) throw InputError("scan-sim: points must be at least 10, got " + std::to_string(config.points));
  if (!(config.noise_m >= 0)) throw InputError("scan-sim: noise_mm must be >= 0, got " + std::to_string(config.noise_m * 1e3));
  if (!(config.outlier_fraction >= 0 && config.outlier_fraction <= 0.5))
    throw InputError("scan-sim: outlier_fraction must be in [0, 0.5], got " + std::to_string(config.outlier_fraction));
  if (config.holes < 0 || !(config.hole_radius_m >= 0)) throw InputError("scan-sim: holes and hole_radius_mm must be >= 0");
  const internal::AreaSampler sampler(mesh);
  if (!(sampler.area() > 0)) throw InputError("scan-sim: the mesh has no surface area");
  if (signed_volume(mesh) < 0) throw InputError("scan-sim: the mesh is oriented inward (negative volume); normals would point in");

  Rng rng(config.seed);
  std::vector<Eigen::Vector3d> centres(static_cast<std::size_t>(config.holes));
  for (auto& c : centres) {
    Eigen::Vector3d n;
    sampler.sample(rng, c, n);
  }
  const auto outliers = static_cast<int>(std::lround(config.outlier_fraction * config.points));
  const int on_surface = config.points - outliers;
  PointCloud cloud;
  cloud.P.resize(config.points, 3);
  if (config.normals) cloud.N.resize(config.points, 3);
  const double r2 = config.hole_radius_m * config.hole_radius_m;
  int written = 0, attempts = 0;
  const int max_attempts = 100 * config.points;
  while (written < on_surface) {
    if (++attempts > max_attempts) throw InputError("scan-sim: the holes cover nearly the whole surface; reduce holes or hole_radius_mm");
    Eigen::Vector3d p, n;
    sampler.sample(rng, p, n);
    bool in_hole = false;
    for (const auto& c : centres) in_hole = in_hole || (p - c).squaredNorm() < r2;
    if (in_hole) continue;
    const Eigen::Vector3d noise(rng.normal(), rng.normal(), rng.normal());
    cloud.P.row(written) = (p + config.noise_m * noise).transpose();
    if (config.normals) cloud.N.row(written) = n.transpose();
    ++written;
  }
  const Eigen::Vector3d lo = mesh.V.colwise().minCoeff(), hi = mesh.V.colwise().maxCoeff();
  const Eigen::Vector3d pad = 0.1 * (hi - lo);
  for (; written < config.points; ++written) {
    for (int k = 0; k < 3; ++k) cloud.P(written, k) = rng.uniform(lo[k] - pad[k], hi[k] + pad[k]);
    if (config.normals) {
      Eigen::Vector3d n(rng.normal(), rng.normal(), rng.normal());
      cloud.N.row(written) = n.normalized().transpose();
    }
  }
  // Interleave outliers with the surface points as a scanner would, deterministically.
  for (Eigen::Index i = cloud.P.rows() - 1; i > 0; --i) {
    const auto j = static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(i + 1)));
    cloud.P.row(i).swap(cloud.P.row(j));
    if (config.normals) cloud.N.row(i).swap(cloud.N.row(j));
  }
  return cloud;
}

}  // namespace arthro::mesh
