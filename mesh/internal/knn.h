#pragma once
// k-nearest-neighbour queries on a point set (CGAL's kd-tree behind a plain interface).
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace arthro::mesh::internal {

class KnnIndex {
 public:
  /// Indexes the rows of `points` (#P by 3); the matrix must outlive the index.
  explicit KnnIndex(const Eigen::MatrixX3d& points);
  ~KnnIndex();
  KnnIndex(const KnnIndex&) = delete;
  KnnIndex& operator=(const KnnIndex&) = delete;

  /// The `k` nearest points to `query`, nearest first, as (row, squared distance).
  void nearest(const Eigen::Vector3d& query, int k, std::vector<std::pair<std::size_t, double>>& out) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

/// The rows of `points` in Morton (Z-curve) order of a 1024^3 grid over their bounding box, ties
/// by row: nearby points come together, for queries that reuse what the previous one touched.
std::vector<std::uint32_t> spatial_order(const Eigen::MatrixX3d& points);

}  // namespace arthro::mesh::internal
