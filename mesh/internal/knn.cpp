#include "mesh/internal/knn.h"

#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/property_map.h>

#include <algorithm>
#include <numeric>

#include "mesh/internal/cgal_mesh.h"

namespace arthro::mesh::internal {

using PointMap = CGAL::Pointer_property_map<Point>::const_type;
using IndexTraits = CGAL::Search_traits_adapter<std::size_t, PointMap, CGAL::Search_traits_3<Kernel>>;
using Search = CGAL::Orthogonal_k_neighbor_search<IndexTraits>;

struct KnnIndex::Tree {
  std::vector<Point> points;
  std::vector<std::size_t> index;
  PointMap map;
  Search::Tree tree;

  explicit Tree(const Eigen::MatrixX3d& P)
      : points(static_cast<std::size_t>(P.rows())),
        index(static_cast<std::size_t>(P.rows())),
        map(CGAL::make_property_map(static_cast<const std::vector<Point>&>(points))),
        tree(index.begin(), index.begin(), Search::Tree::Splitter(), IndexTraits(map)) {
    for (Eigen::Index i = 0; i < P.rows(); ++i) points[static_cast<std::size_t>(i)] = Point(P(i, 0), P(i, 1), P(i, 2));
    std::iota(index.begin(), index.end(), 0);
    tree.insert(index.begin(), index.end());
    tree.build();
  }
};

KnnIndex::KnnIndex(const Eigen::MatrixX3d& points) : tree_(std::make_unique<Tree>(points)) {}

KnnIndex::~KnnIndex() = default;

void KnnIndex::nearest(const Eigen::Vector3d& query, int k, std::vector<std::pair<std::size_t, double>>& out) const {
  out.clear();
  Search search(tree_->tree, Point(query.x(), query.y(), query.z()), static_cast<unsigned>(k), 0, true, Search::Distance(tree_->map));
  for (const auto& [id, d2] : search) out.emplace_back(id, d2);
}

std::vector<std::uint32_t> spatial_order(const Eigen::MatrixX3d& points) {
  const auto n = static_cast<std::size_t>(points.rows());
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  if (n == 0) return {};
  const Eigen::RowVector3d lo = points.colwise().minCoeff(), span = (points.colwise().maxCoeff() - lo).cwiseMax(1e-300);
  const auto spread = [](std::uint64_t x) {  // 10 bits to every third of 30
    x &= 0x3FF;
    x = (x | (x << 16)) & 0x30000FF;
    x = (x | (x << 8)) & 0x300F00F;
    x = (x | (x << 4)) & 0x30C30C3;
    x = (x | (x << 2)) & 0x9249249;
    return x;
  };
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t key = 0;
    for (int k = 0; k < 3; ++k) {
      const double t = (points(static_cast<Eigen::Index>(i), k) - lo[k]) / span[k];
      key |= spread(static_cast<std::uint64_t>(std::clamp(t, 0.0, 1.0) * 1023.0)) << k;
    }
    keyed[i] = {key, static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = keyed[i].second;
  return order;
}

}  // namespace arthro::mesh::internal
