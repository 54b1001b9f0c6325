#include "mesh/cleanup.h"

#include <CGAL/grid_simplify_point_set.h>
#include <CGAL/jet_estimate_normals.h>
#include <CGAL/mst_orient_normals.h>
#include <CGAL/property_map.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>

#include "common/error.h"
#include "common/parallel.h"
#include "mesh/internal/cgal_mesh.h"
#include "mesh/internal/knn.h"

namespace arthro::mesh {

using internal::Point;
using internal::Vector;
using PointWithNormal = std::pair<Point, Vector>;
using PointMap = CGAL::First_of_pair_property_map<PointWithNormal>;
using NormalMap = CGAL::Second_of_pair_property_map<PointWithNormal>;

namespace {


// Each point's nearest neighbours (itself excluded), nearest first: `width` of them per point in
// one flat list, for the outlier tests to share one search (the plane test runs on what the
// statistical test kept, whose neighbours are these less the removed).
struct Neighbours {
  int width = 0;
  std::vector<std::uint32_t> id;
  std::vector<double> mean_distance;  // over the first k
  const std::uint32_t* of(std::size_t i) const { return id.data() + i * static_cast<std::size_t>(width); }
};

Neighbours nearest_neighbours(const Eigen::MatrixX3d& points, int k, int width) {
  const internal::KnnIndex index(points);
  Neighbours out;
  out.width = width;
  const auto n = static_cast<std::size_t>(points.rows());
  out.id.assign(n * static_cast<std::size_t>(width), std::numeric_limits<std::uint32_t>::max());
  out.mean_distance.assign(n, 0.0);
  // Queried in the order of a space-filling curve, so consecutive searches walk the same part of
  // the tree (each point's answer is its own: the order changes no result).
  const std::vector<std::uint32_t> order = internal::spatial_order(points);
  parallel_for(n, [&](std::size_t begin, std::size_t end) {
    std::vector<std::pair<std::size_t, double>> found;
    for (std::size_t q = begin; q < end; ++q) {
      const std::size_t i = order[q];
      index.nearest(points.row(static_cast<Eigen::Index>(i)).transpose(), width + 1, found);
      double sum = 0;
      int m = 0, w = 0;
      for (const auto& [id, d2] : found) {
        if (id == i) continue;
        if (m < k) sum += std::sqrt(d2), ++m;
        if (w < width) out.id[i * static_cast<std::size_t>(width) + static_cast<std::size_t>(w++)] = static_cast<std::uint32_t>(id);
      }
      out.mean_distance[i] = m > 0 ? sum / m : 0.0;
    }
  });
  return out;
}

// Distance of each point to the least-squares plane of its k nearest neighbours (itself
// excluded), divided by the neighbours' RMS distance to that plane. `rows` are the points
// tested (rows of `points`, increasing); a point's neighbours are the first k of `near` that
// are in `rows`, or, when fewer than k of its listed neighbours are, a search among `rows`.
std::vector<double> plane_residual_ratios(const Eigen::MatrixX3d& points, const std::vector<std::size_t>& rows, const Neighbours& near, int k) {
  std::vector<char> tested(static_cast<std::size_t>(points.rows()), 0);
  for (const std::size_t r : rows) tested[r] = 1;
  Eigen::MatrixX3d kept(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t j = 0; j < rows.size(); ++j) kept.row(static_cast<Eigen::Index>(j)) = points.row(static_cast<Eigen::Index>(rows[j]));
  std::unique_ptr<internal::KnnIndex> fallback;  // built only if a point needs it
  std::vector<std::size_t> short_listed;
  std::vector<double> ratio(rows.size(), 0.0);
  auto fit = [&](std::size_t j, const Eigen::MatrixX3d& local, int n) {
    if (n < 3) return;
    const Eigen::RowVector3d centroid = local.topRows(n).colwise().mean();
    const Eigen::MatrixX3d centred = local.topRows(n).rowwise() - centroid;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(centred.transpose() * centred);
    const Eigen::Vector3d normal = eig.eigenvectors().col(0);
    const double rms = std::sqrt(std::max(eig.eigenvalues()[0], 0.0) / n);
    const double offset = std::abs((kept.row(static_cast<Eigen::Index>(j)) - centroid).dot(normal.transpose()));
    ratio[j] = rms > 0 ? offset / rms : (offset > 0 ? 1e30 : 0.0);
  };
  std::vector<char> needs_search(rows.size(), 0);
  parallel_for(rows.size(), [&](std::size_t begin, std::size_t end) {
    Eigen::MatrixX3d local(k, 3);
    for (std::size_t j = begin; j < end; ++j) {
      const std::uint32_t* list = near.of(rows[j]);
      int n = 0;
      for (int w = 0; w < near.width && n < k; ++w)
        if (list[w] != std::numeric_limits<std::uint32_t>::max() && tested[list[w]]) local.row(n++) = points.row(static_cast<Eigen::Index>(list[w]));
      if (n < k && n < static_cast<int>(rows.size()) - 1) {
        needs_search[j] = 1;
        continue;
      }
      fit(j, local, n);
    }
  });
  for (std::size_t j = 0; j < rows.size(); ++j)
    if (needs_search[j]) short_listed.push_back(j);
  if (!short_listed.empty()) {
    fallback = std::make_unique<internal::KnnIndex>(kept);
    parallel_for(short_listed.size(), [&](std::size_t begin, std::size_t end) {
      std::vector<std::pair<std::size_t, double>> found;
      Eigen::MatrixX3d local(k, 3);
      for (std::size_t s = begin; s < end; ++s) {
        const std::size_t j = short_listed[s];
        fallback->nearest(kept.row(static_cast<Eigen::Index>(j)).transpose(), k + 1, found);
        int n = 0;
        for (const auto& [id, d2] : found)
          if (id != j && n < k) local.row(n++) = kept.row(static_cast<Eigen::Index>(id));
        fit(j, local, n);
      }
    });
  }
  return ratio;
}

void require_not_flat(const Eigen::MatrixX3d& P) {
  const Eigen::RowVector3d centroid = P.colwise().mean();
  const Eigen::MatrixX3d centred = P.rowwise() - centroid;
  const Eigen::Matrix3d cov = centred.transpose() * centred / static_cast<double>(P.rows());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(0.0);
  if (ev[2] <= 0.0 || std::sqrt(ev[0]) < 1e-6 * std::sqrt(ev[2]))
    throw InputError("point cloud is flat: all " + std::to_string(P.rows()) +
                     " points lie on one plane (or line), which encloses no volume to reconstruct");
}

}  // namespace

double average_spacing(const Eigen::MatrixX3d& points, int k) {
  if (points.rows() < k + 1) return 0.0;
  const auto mean = nearest_neighbours(points, k, k).mean_distance;
  return std::accumulate(mean.begin(), mean.end(), 0.0) / static_cast<double>(mean.size());
}

CleanupResult clean_point_cloud(const PointCloud& cloud, const CleanupConfig& config, Progress& progress) {
  const int min_points = std::max(config.outlier_neighbors, config.normal_neighbors) + 1;
  if (cloud.size() < min_points)
    throw InputError("point cloud has " + std::to_string(cloud.size()) + " points; cleanup needs at least " +
                     std::to_string(min_points) + " (outlier_neighbors/normal_neighbors + 1)");
  require_not_flat(cloud.P);
  CleanupResult result;
  result.report.input_points = cloud.size();

  std::vector<PointWithNormal> points(static_cast<std::size_t>(cloud.size()));
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    points[static_cast<std::size_t>(i)].first = Point(cloud.P(i, 0), cloud.P(i, 1), cloud.P(i, 2));
    if (cloud.has_normals()) points[static_cast<std::size_t>(i)].second = Vector(cloud.N(i, 0), cloud.N(i, 1), cloud.N(i, 2));
  }

  // One neighbour search serves both outlier tests: the statistical test's k, and enough spare
  // (kNeighbourSpare) that a point keeps k neighbours after the statistical test's removals.
  constexpr int kNeighbourSpare = 8;
  Neighbours near;
  std::vector<std::size_t> rows(points.size());  // the input rows still kept
  std::iota(rows.begin(), rows.end(), 0);
  auto search = [&] { near = nearest_neighbours(cloud.P, config.outlier_neighbors, config.outlier_neighbors + kNeighbourSpare); };
  if (config.outlier_sigma > 0) {
    auto step = progress.step("outlier_removal");
    search();
    const auto& mean = near.mean_distance;
    const double mu = std::accumulate(mean.begin(), mean.end(), 0.0) / static_cast<double>(mean.size());
    double var = 0;
    for (double m : mean) var += (m - mu) * (m - mu);
    const double sigma = std::sqrt(var / static_cast<double>(mean.size()));
    const double limit = mu + config.outlier_sigma * sigma;
    std::vector<std::size_t> kept;
    kept.reserve(rows.size());
    for (const std::size_t r : rows)
      if (mean[r] <= limit) kept.push_back(r);
    result.report.outliers_removed = static_cast<std::int64_t>(rows.size() - kept.size());
    rows.swap(kept);
  }

  if (config.plane_outlier_sigma > 0) {
    auto step = progress.step("plane_outlier_removal");
    if (near.width == 0) search();
    const auto ratio = plane_residual_ratios(cloud.P, rows, near, config.outlier_neighbors);
    std::vector<std::size_t> kept;
    kept.reserve(rows.size());
    for (std::size_t j = 0; j < rows.size(); ++j)
      if (ratio[j] <= config.plane_outlier_sigma) kept.push_back(rows[j]);
    result.report.plane_outliers_removed = static_cast<std::int64_t>(rows.size() - kept.size());
    rows.swap(kept);
  }
  if (rows.size() != points.size()) {
    std::vector<PointWithNormal> kept;
    kept.reserve(rows.size());
    for (const std::size_t r : rows) kept.push_back(points[r]);
    points.swap(kept);
  }

  if (config.grid_cell_m > 0) {
    auto step = progress.step("grid_simplification");
    const std::size_t before = points.size();
    points.erase(CGAL::grid_simplify_point_set(points, config.grid_cell_m, CGAL::parameters::point_map(PointMap())), points.end());
    result.report.simplified_away = static_cast<std::int64_t>(before - points.size());
  }
  if (points.size() < static_cast<std::size_t>(min_points))
    throw InputError("only " + std::to_string(points.size()) + " points are left after cleanup; lower outlier_sigma or grid_cell_mm");

  if (!cloud.has_normals()) {
    auto step = progress.step("normal_estimation");
    const auto k = static_cast<unsigned>(config.normal_neighbors);
    CGAL::jet_estimate_normals<CGAL::Sequential_tag>(points, k, CGAL::parameters::point_map(PointMap()).normal_map(NormalMap()));
    auto unoriented = CGAL::mst_orient_normals(points, k, CGAL::parameters::point_map(PointMap()).normal_map(NormalMap()));
    result.report.normals_unoriented_removed = static_cast<std::int64_t>(std::distance(unoriented, points.end()));
    points.erase(unoriented, points.end());
    result.report.normals_estimated = true;
    if (points.size() < static_cast<std::size_t>(min_points))
      throw ProcessError("normal orientation failed: only " + std::to_string(points.size()) +
                         " points could be oriented (duplicate points or a cloud in separate pieces?); raise normal_neighbors or supply normals");
    if (result.report.normals_unoriented_removed > 0)
      progress.warn("normal orientation: " + std::to_string(result.report.normals_unoriented_removed) +
                    " points could not be oriented and were removed");
  }

  result.cloud.P.resize(static_cast<Eigen::Index>(points.size()), 3);
  result.cloud.N.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& [p, n] = points[i];
    result.cloud.P.row(static_cast<Eigen::Index>(i)) << p.x(), p.y(), p.z();
    const double len = std::sqrt(n.squared_length());
    result.cloud.N.row(static_cast<Eigen::Index>(i)) << n.x() / len, n.y() / len, n.z() / len;
  }
  {
    auto step = progress.step("spacing");
    // When the cloud is the input's kept rows in their order (its own normals, no grid), the
    // outlier tests' neighbour lists hold each point's 6 nearest kept neighbours (or say that
    // they do not): no third search.
    constexpr int kSpacingNeighbours = 6;
    bool listed = near.width >= kSpacingNeighbours && cloud.has_normals() && !(config.grid_cell_m > 0) && rows.size() > static_cast<std::size_t>(kSpacingNeighbours);
    if (listed) {
      std::vector<char> kept(static_cast<std::size_t>(cloud.size()), 0);
      for (const std::size_t r : rows) kept[r] = 1;
      std::vector<double> mean(rows.size(), 0.0);
      std::vector<char> short_list(rows.size(), 0);
      parallel_for(rows.size(), [&](std::size_t begin, std::size_t end) {
        for (std::size_t j = begin; j < end; ++j) {
          const std::uint32_t* list = near.of(rows[j]);
          double sum = 0;
          int n = 0;
          for (int w = 0; w < near.width && n < kSpacingNeighbours; ++w)
            if (list[w] != std::numeric_limits<std::uint32_t>::max() && kept[list[w]])
              sum += std::sqrt((cloud.P.row(static_cast<Eigen::Index>(list[w])) - cloud.P.row(static_cast<Eigen::Index>(rows[j]))).squaredNorm()), ++n;
          if (n < kSpacingNeighbours) short_list[j] = 1;
          mean[j] = sum / kSpacingNeighbours;
        }
      });
      for (const char c : short_list) listed = listed && !c;
      if (listed) result.report.average_spacing_m = std::accumulate(mean.begin(), mean.end(), 0.0) / static_cast<double>(mean.size());
    }
    if (!listed) result.report.average_spacing_m = average_spacing(result.cloud.P, kSpacingNeighbours);
  }
  return result;
}

}  // namespace arthro::mesh
