#pragma once
// k-nearest-neighbour queries on a point set (CGAL's kd-tree behind a plain interface).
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

}  // namespace arthro::mesh::internal
