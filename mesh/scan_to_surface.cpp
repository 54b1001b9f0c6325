#include "mesh/scan_to_surface.h"

#include <algorithm>

#include "common/error.h"
#include "common/random.h"
#include "mesh/subdivide.h"

namespace arthro::mesh {

namespace {

void add_fixes(std::map<std::string, std::int64_t>& total, const std::map<std::string, std::int64_t>& more) {
  for (const auto& [key, count] : more) total[key] += count;
}

std::string describe(const Topology& t, std::int64_t self_intersections) {
  return std::to_string(t.boundary_edges) + " boundary edges, " + std::to_string(t.non_manifold_edges) + " non-manifold edges, " +
         std::to_string(t.non_manifold_vertices) + " non-manifold vertices, " + std::to_string(self_intersections) + " self-intersecting face pairs";
}

// A uniform random subset of `n` points (partial Fisher-Yates from a fixed seed), in input order.
PointCloud subsample(const PointCloud& cloud, int n) {
  std::vector<Eigen::Index> index(static_cast<std::size_t>(cloud.size()));
  for (std::size_t i = 0; i < index.size(); ++i) index[i] = static_cast<Eigen::Index>(i);
  Rng rng(1);
  for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) std::swap(index[i], index[i + rng.below(index.size() - i)]);
  index.resize(static_cast<std::size_t>(n));
  std::sort(index.begin(), index.end());
  PointCloud out;
  out.P.resize(n, 3);
  out.N.resize(cloud.has_normals() ? n : 0, 3);
  for (int i = 0; i < n; ++i) {
    out.P.row(i) = cloud.P.row(index[static_cast<std::size_t>(i)]);
    if (cloud.has_normals()) out.N.row(i) = cloud.N.row(index[static_cast<std::size_t>(i)]);
  }
  return out;
}

}  // namespace

ScanToSurfaceResult scan_to_surface(const PointCloud& scan, const ScanToSurfaceConfig& config, Progress& progress) {
  ScanToSurfaceResult result;
  CleanupResult cleaned = clean_point_cloud(scan, config.cleanup, progress);
  result.cleanup = cleaned.report;
  result.cleaned = std::move(cleaned.cloud);

  // A surface of F faces has about F/2 vertices; fewer scan points than that cannot say where
  // they go, and the surface would be invented rather than measured.
  const int target = config.decimate.target_faces;
  if (target > 0 && result.cleaned.size() < target / 2)
    throw ProcessError("the scan has " + std::to_string(result.cleaned.size()) + " points after cleanup, too few for a " + std::to_string(target) +
                       "-face surface (it needs at least one point per output vertex, " + std::to_string(target / 2) +
                       "); lower the face target to at most " + std::to_string(2 * result.cleaned.size()) + " (--target-faces) or scan denser");
  TriMesh mesh;
  double poisson_spacing = result.cleanup.average_spacing_m;
  if (config.reconstruct.method == ReconstructionMethod::poisson && result.cleaned.size() > config.reconstruct.max_poisson_points) {
    // The subsample is sparser: its spacing sets the contouring scale.
    const PointCloud subset = subsample(result.cleaned, config.reconstruct.max_poisson_points);
    poisson_spacing = average_spacing(subset.P);
    mesh = reconstruct_surface(subset, poisson_spacing, config.reconstruct, progress);
  } else {
    mesh = reconstruct_surface(result.cleaned, result.cleanup.average_spacing_m, config.reconstruct, progress);
  }
  RepairResult repaired = repair_mesh(mesh, config.repair, progress);
  add_fixes(result.fixes, repaired.fixes);
  mesh = std::move(repaired.mesh);
  if (mesh.empty()) throw ProcessError("reconstruction left no surface after repair; the scan may be too sparse or its normals inconsistent");

  // The fit's distance limits scale with the spacing Poisson saw: its errors do.
  const double spacing = poisson_spacing;
  const ReconstructConfig& rc = config.reconstruct;
  if (rc.method == ReconstructionMethod::poisson && rc.fit_neighbors > 0) {
    if (topology(mesh).closed_manifold() && rc.refine_levels > 0) {
      auto step = progress.step("refine");
      mesh = subdivide_loop(mesh, rc.refine_levels);
    }
    {
      auto step = progress.step("fit_to_points");
      fit_to_points(mesh, result.cleaned, rc.fit_neighbors, rc.fit_max_distance_spacings * spacing, rc.fit_max_offset_spacings * spacing, rc.fit_refit_residual,
                    rc.fit_cubic_residual);
    }
  }

  mesh = smooth(mesh, config.smooth, progress);
  mesh = remesh(mesh, config.remesh, progress);

  // The fit can fold a wall thinner than the noise; repair that before decimating.
  RepairResult refitted = repair_mesh(mesh, config.repair, progress);
  add_fixes(result.fixes, refitted.fixes);
  mesh = std::move(refitted.mesh);
  const Topology before_decimation = topology(mesh);
  if (!before_decimation.closed_manifold())
    throw ProcessError("the reconstructed surface is not closed after repair (" + describe(before_decimation, refitted.self_intersections_left) +
                       "); enable repair.fill_holes or raise repair.max_hole_edges");
  DecimateResult decimated = decimate(mesh, config.decimate, progress);
  mesh = std::move(decimated.mesh);

  // Decimation and the fit can fold a thin region; check, and repair once more if they did.
  {
    auto step = progress.step("validate");
    result.metrics = mesh_metrics(mesh);
  }
  if (result.metrics.self_intersections > 0 || !result.metrics.topology.closed_manifold()) {
    RepairResult again = repair_mesh(mesh, config.repair, progress);
    add_fixes(result.fixes, again.fixes);
    mesh = std::move(again.mesh);
    result.metrics = mesh_metrics(mesh);
  }
  if (result.metrics.self_intersections > 0 || !result.metrics.topology.closed_manifold())
    throw ProcessError("could not produce a closed, self-intersection-free surface: " + describe(result.metrics.topology, result.metrics.self_intersections) +
                       "; try a larger decimate.target_faces or reconstruct.distance_spacings");
  {
    auto step = progress.step("distance_to_scan");
    result.scan_to_mesh = distance_stats(point_to_mesh_distances(result.cleaned.P, mesh));
  }
  result.mesh = std::move(mesh);
  return result;
}

}  // namespace arthro::mesh
