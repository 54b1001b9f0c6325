#include "mesh/internal/knn.h"

#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/property_map.h>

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

}  // namespace arthro::mesh::internal
