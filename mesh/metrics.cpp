#include "mesh/metrics.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Side_of_triangle_mesh.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>

#include "common/parallel.h"
#include "common/random.h"
#include "mesh/internal/area_sampler.h"
#include "mesh/internal/cgal_mesh.h"
#include "mesh/internal/knn.h"
#include "mesh/internal/self_intersections.h"

namespace arthro::mesh {

using internal::Kernel;
using internal::Point;
using internal::SurfaceMesh;

MeshMetrics mesh_metrics(const TriMesh& mesh, bool with_self_intersections) {
  MeshMetrics m;
  m.faces = mesh.num_faces();
  m.vertices = mesh.num_vertices();
  m.topology = topology(mesh);
  m.volume_m3 = signed_volume(mesh);
  m.area_m2 = surface_area(mesh);
  if (mesh.num_vertices() > 0) {
    m.bbox_min_m = mesh.V.colwise().minCoeff().transpose();
    m.bbox_max_m = mesh.V.colwise().maxCoeff().transpose();
  }
  double max_cos = -1.0, max_aspect = 0, sum_aspect = 0;  // the smallest angle has the largest cosine
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d p[3] = {mesh.V.row(mesh.F(f, 0)), mesh.V.row(mesh.F(f, 1)), mesh.V.row(mesh.F(f, 2))};
    double e[3];
    for (int k = 0; k < 3; ++k) e[k] = (p[(k + 1) % 3] - p[k]).norm();
    const double area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d u = p[(k + 1) % 3] - p[k], w = p[(k + 2) % 3] - p[k];
      const double denom = u.norm() * w.norm();
      if (denom > 0) max_cos = std::max(max_cos, std::clamp(u.dot(w) / denom, -1.0, 1.0));
    }
    const double s = 0.5 * (e[0] + e[1] + e[2]);
    const double inradius = s > 0 ? area / s : 0;
    const double aspect = inradius > 0 ? std::max({e[0], e[1], e[2]}) / (2.0 * std::sqrt(3.0) * inradius) : 1e30;
    max_aspect = std::max(max_aspect, aspect);
    sum_aspect += std::min(aspect, 1e6);
  }
  m.min_angle_rad = mesh.num_faces() > 0 ? std::acos(max_cos) : 0.0;
  m.max_aspect_ratio = max_aspect;
  m.mean_aspect_ratio = mesh.num_faces() > 0 ? sum_aspect / static_cast<double>(mesh.num_faces()) : 0.0;
  if (with_self_intersections) m.self_intersections = count_self_intersections(mesh);
  return m;
}

std::int64_t count_self_intersections(const TriMesh& mesh) {
  return internal::count_self_intersections(mesh);
}

DistanceStats distance_stats(std::vector<double> d) {
  DistanceStats s;
  s.samples = static_cast<std::int64_t>(d.size());
  if (d.empty()) return s;
  s.mean_m = std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(d.size());
  const auto k = static_cast<std::size_t>(std::floor(0.99 * static_cast<double>(d.size() - 1)));
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(k), d.end());
  s.p99_m = d[k];
  s.max_m = *std::max_element(d.begin(), d.end());
  return s;
}

std::vector<double> point_to_mesh_distances(const Eigen::MatrixX3d& points, const TriMesh& mesh) {
  using Primitive = CGAL::AABB_face_graph_triangle_primitive<SurfaceMesh>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
  const SurfaceMesh sm = internal::to_surface_mesh(mesh);
  Tree tree(faces(sm).first, faces(sm).second, sm);
  tree.accelerate_distance_queries();
  std::vector<double> d(static_cast<std::size_t>(points.rows()));
  // Queried along a space-filling curve, each search starting from the previous one's closest
  // point (a hint bounds the search; the answer is the same closest point).
  const std::vector<std::uint32_t> order = internal::spatial_order(points);
  parallel_for(d.size(), [&](std::size_t begin, std::size_t end) {
    std::optional<Point> hint;
    for (std::size_t q = begin; q < end; ++q) {
      const auto r = static_cast<Eigen::Index>(order[q]);
      const Point p(points(r, 0), points(r, 1), points(r, 2));
      hint = hint ? tree.closest_point(p, *hint) : tree.closest_point(p);
      d[order[q]] = std::sqrt(CGAL::squared_distance(p, *hint));
    }
  });
  return d;
}

std::vector<double> signed_distances(const Eigen::MatrixX3d& points, const TriMesh& mesh) {
  using Primitive = CGAL::AABB_face_graph_triangle_primitive<SurfaceMesh>;
  using Traits = CGAL::AABB_traits<Kernel, Primitive>;
  using Tree = CGAL::AABB_tree<Traits>;
  const SurfaceMesh sm = internal::to_surface_mesh(mesh);
  Tree tree(faces(sm).first, faces(sm).second, sm);
  tree.accelerate_distance_queries();
  const CGAL::Side_of_triangle_mesh<SurfaceMesh, Kernel, CGAL::Default, Tree> side(tree);
  std::vector<double> d(static_cast<std::size_t>(points.rows()));
  for (std::size_t i = 0; i < d.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    const Point p(points(r, 0), points(r, 1), points(r, 2));
    const double unsigned_distance = std::sqrt(tree.squared_distance(p));
    d[i] = side(p) == CGAL::ON_BOUNDED_SIDE ? -unsigned_distance : unsigned_distance;
  }
  return d;
}

Eigen::MatrixX3d sample_surface(const TriMesh& mesh, int n, std::uint64_t seed) {
  const internal::AreaSampler sampler(mesh);
  Rng rng(seed);
  Eigen::MatrixX3d out(n, 3);
  Eigen::Vector3d p, normal;
  for (int i = 0; i < n; ++i) {
    sampler.sample(rng, p, normal);
    out.row(i) = p.transpose();
  }
  return out;
}

SymmetricDistance mesh_to_mesh_distance(const TriMesh& a, const TriMesh& b, int samples, std::uint64_t seed) {
  auto one_way = [&](const TriMesh& from, const TriMesh& to, std::uint64_t s) {
    Eigen::MatrixX3d q(samples + from.num_vertices(), 3);
    q << sample_surface(from, samples, s), from.V;
    return point_to_mesh_distances(q, to);
  };
  std::vector<double> ab = one_way(a, b, seed), ba = one_way(b, a, seed + 1);
  SymmetricDistance out;
  out.forward = distance_stats(ab);
  out.backward = distance_stats(ba);
  ab.insert(ab.end(), ba.begin(), ba.end());
  out.both = distance_stats(std::move(ab));
  return out;
}

}  // namespace arthro::mesh
