#include "mesh/thickness.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>

#include <algorithm>
#include <numeric>

#include "common/parallel.h"
#include "mesh/internal/cgal_mesh.h"

namespace arthro::mesh {

namespace {

using internal::Kernel;
using Triangle = Kernel::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

internal::Point point(const TriMesh& m, int v) { return {m.V(v, 0), m.V(v, 1), m.V(v, 2)}; }

}  // namespace

WallThickness wall_thickness(const TriMesh& mesh) {
  WallThickness result;
  const auto n = static_cast<std::size_t>(mesh.num_faces());
  result.per_face_m.assign(n, std::numeric_limits<double>::infinity());
  if (n == 0) return result;
  std::vector<Triangle> triangles;
  triangles.reserve(n);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    triangles.emplace_back(point(mesh, mesh.F(f, 0)), point(mesh, mesh.F(f, 1)), point(mesh, mesh.F(f, 2)));
  Tree tree(triangles.begin(), triangles.end());
  tree.accelerate_distance_queries();

  std::vector<char> escaped(n, 0);
  parallel_for(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t f = begin; f < end; ++f) {
      const Triangle& t = triangles[f];
      if (t.is_degenerate()) continue;
      const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
      const Eigen::Vector3d centroid = (a + b + c) / 3.0;
      const Eigen::Vector3d inward = -(b - a).cross(c - a).normalized();
      const internal::Point origin(centroid.x(), centroid.y(), centroid.z());
      const Kernel::Ray_3 ray(origin, Kernel::Vector_3(inward.x(), inward.y(), inward.z()));
      const auto self = triangles.begin() + static_cast<std::ptrdiff_t>(f);
      const auto hit = tree.first_intersection(ray, [&](Iterator id) { return id == self; });
      if (!hit) {
        escaped[f] = 1;
        continue;
      }
      if (const auto* p = boost::get<internal::Point>(&hit->first)) {
        result.per_face_m[f] = std::sqrt(CGAL::to_double(CGAL::squared_distance(origin, *p)));
      } else if (const auto* s = boost::get<Kernel::Segment_3>(&hit->first)) {
        // The ray runs inside a face coplanar with it: the nearer end is the opposite wall.
        result.per_face_m[f] = std::sqrt(std::min(CGAL::to_double(CGAL::squared_distance(origin, s->source())),
                                                  CGAL::to_double(CGAL::squared_distance(origin, s->target()))));
      }
    }
  });
  for (std::size_t f = 0; f < n; ++f) {
    result.rays_escaped += escaped[f];
    if (result.per_face_m[f] < result.min_m) {
      result.min_m = result.per_face_m[f];
      result.min_face = static_cast<Eigen::Index>(f);
    }
  }
  return result;
}

std::vector<ThinRegion> thin_regions(const TriMesh& mesh, const WallThickness& thickness, double bound_m) {
  const auto n = static_cast<std::size_t>(mesh.num_faces());
  // Union-find over thin faces that share a vertex.
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<std::int64_t> first_face_of_vertex(static_cast<std::size_t>(mesh.num_vertices()), -1);
  const auto thin = [&](std::size_t f) { return thickness.per_face_m[f] < bound_m; };
  for (std::size_t f = 0; f < n; ++f) {
    if (!thin(f)) continue;
    for (int k = 0; k < 3; ++k) {
      auto& first = first_face_of_vertex[static_cast<std::size_t>(mesh.F(static_cast<Eigen::Index>(f), k))];
      if (first < 0) first = static_cast<std::int64_t>(f);
      else parent[find(f)] = find(static_cast<std::size_t>(first));
    }
  }
  std::vector<ThinRegion> regions;
  std::vector<std::int64_t> region_of_root(n, -1);
  for (std::size_t f = 0; f < n; ++f) {
    if (!thin(f)) continue;
    auto& r = region_of_root[find(f)];
    if (r < 0) {
      r = static_cast<std::int64_t>(regions.size());
      regions.push_back({0, 0, std::numeric_limits<double>::infinity(), Eigen::Vector3d::Zero()});
    }
    ThinRegion& region = regions[static_cast<std::size_t>(r)];
    const auto fi = static_cast<Eigen::Index>(f);
    const Eigen::Vector3d a = mesh.V.row(mesh.F(fi, 0)), b = mesh.V.row(mesh.F(fi, 1)), c = mesh.V.row(mesh.F(fi, 2));
    ++region.faces;
    region.area_m2 += 0.5 * (b - a).cross(c - a).norm();
    if (thickness.per_face_m[f] < region.min_thickness_m) {
      region.min_thickness_m = thickness.per_face_m[f];
      region.p_thinnest_m = (a + b + c) / 3.0;
    }
  }
  std::stable_sort(regions.begin(), regions.end(), [](const ThinRegion& x, const ThinRegion& y) { return x.min_thickness_m < y.min_thickness_m; });
  return regions;
}

}  // namespace arthro::mesh
