#include "mesh/signed_distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "common/error.h"
#include "common/parallel.h"
#include "mesh/internal/cgal_mesh.h"

namespace arthro::mesh {

using internal::Kernel;
using internal::Point;

struct SignedDistance::Impl {
  using Triangle = Kernel::Triangle_3;
  using Iterator = std::vector<Triangle>::const_iterator;
  using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

  TriMesh mesh;
  std::vector<Triangle> triangles;
  Tree tree;
  Eigen::MatrixX3d face_normal, vertex_normal;
  std::map<std::pair<int, int>, Eigen::Vector3d> edge_normal;  // sum of the two faces' normals
  Eigen::Vector3d lo, hi;

  Eigen::Vector3d corner(Eigen::Index f, int k) const { return mesh.V.row(mesh.F(f, k)).transpose(); }

  // The pseudo-normal of the feature of face f nearest to c: its vertex, its edge or itself.
  Eigen::Vector3d pseudo_normal(Eigen::Index f, const Eigen::Vector3d& c) const {
    const Eigen::Vector3d a = corner(f, 0), b = corner(f, 1), d = corner(f, 2);
    // Barycentric coordinates of c in (a, b, d).
    const Eigen::Vector3d e0 = b - a, e1 = d - a, r = c - a;
    const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1), d20 = r.dot(e0), d21 = r.dot(e1);
    const double den = d00 * d11 - d01 * d01;
    if (!(den > 0)) return face_normal.row(f).transpose();
    const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den, u = 1.0 - v - w;
    const double bary[3] = {u, v, w};
    constexpr double kTol = 1e-9;
    int zero = 0, one = -1;
    bool on_edge[3] = {false, false, false};  // opposite corner k
    for (int k = 0; k < 3; ++k) {
      if (bary[k] <= kTol) on_edge[k] = true, ++zero;
      if (bary[k] >= 1.0 - kTol) one = k;
    }
    if (one >= 0 || zero >= 2) {
      if (one < 0)
        for (int k = 0; k < 3; ++k)
          if (!on_edge[k]) one = k;
      return vertex_normal.row(mesh.F(f, one)).transpose();
    }
    if (zero == 1)
      for (int k = 0; k < 3; ++k)
        if (on_edge[k]) {
          int i = mesh.F(f, (k + 1) % 3), j = mesh.F(f, (k + 2) % 3);
          const auto it = edge_normal.find({std::min(i, j), std::max(i, j)});
          if (it != edge_normal.end()) return it->second;
        }
    return face_normal.row(f).transpose();
  }

  double distance(const Eigen::Vector3d& p) const {
    const auto [point, id] = tree.closest_point_and_primitive(Point(p.x(), p.y(), p.z()));
    const Eigen::Vector3d c(point.x(), point.y(), point.z());
    const auto f = static_cast<Eigen::Index>(id - triangles.begin());
    const double d = (p - c).norm();
    return (p - c).dot(pseudo_normal(f, c)) < 0 ? -d : d;
  }
};

SignedDistance::SignedDistance(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (mesh.num_faces() == 0) throw InputError("signed distance: the mesh has no faces");
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.num_vertices()) throw InputError("signed distance: a face's vertex index is out of range");
  m.mesh = mesh;
  m.face_normal.setZero(mesh.num_faces(), 3);
  m.vertex_normal.setZero(mesh.num_vertices(), 3);
  m.triangles.reserve(static_cast<std::size_t>(mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Vector3d p[3];
    for (int k = 0; k < 3; ++k) p[k] = m.corner(f, k);
    m.triangles.emplace_back(Point(p[0].x(), p[0].y(), p[0].z()), Point(p[1].x(), p[1].y(), p[1].z()), Point(p[2].x(), p[2].y(), p[2].z()));
    const Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
    if (!(n.norm() > 0)) continue;  // a degenerate face adds no normal
    const Eigen::Vector3d unit = n.normalized();
    m.face_normal.row(f) = unit.transpose();
    for (int k = 0; k < 3; ++k) {
      // Angle-weighted vertex normal.
      const Eigen::Vector3d u = (p[(k + 1) % 3] - p[k]).normalized(), w = (p[(k + 2) % 3] - p[k]).normalized();
      m.vertex_normal.row(mesh.F(f, k)) += std::acos(std::clamp(u.dot(w), -1.0, 1.0)) * unit.transpose();
      const int i = mesh.F(f, k), j = mesh.F(f, (k + 1) % 3);
      auto [it, fresh] = m.edge_normal.try_emplace({std::min(i, j), std::max(i, j)}, Eigen::Vector3d::Zero());
      it->second += unit;
    }
  }
  m.tree.insert(m.triangles.begin(), m.triangles.end());
  m.tree.build();
  m.tree.accelerate_distance_queries();
  m.lo = mesh.V.colwise().minCoeff().transpose();
  m.hi = mesh.V.colwise().maxCoeff().transpose();
}

SignedDistance::~SignedDistance() = default;

double SignedDistance::operator()(const Eigen::Vector3d& p) const { return impl_->distance(p); }

std::vector<double> SignedDistance::values(const Eigen::MatrixX3d& points) const {
  std::vector<double> d(static_cast<std::size_t>(points.rows()));
  parallel_for(d.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) d[i] = impl_->distance(points.row(static_cast<Eigen::Index>(i)).transpose());
  });
  return d;
}

std::vector<double> SignedDistance::values_near(const Eigen::MatrixX3d& points) const {
  const Impl& m = *impl_;
  std::vector<double> d(static_cast<std::size_t>(points.rows()));
  if (points.rows() == 0) return d;
  // Each point's nearest surface point seeds the next point's search: neighbouring grid
  // nodes have nearby nearest points, so the tree is pruned from the start.
  auto point = [&](Eigen::Index i) { return Point(points(i, 0), points(i, 1), points(i, 2)); };
  auto hint = m.tree.closest_point_and_primitive(point(0));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    if (i > 0) hint = m.tree.closest_point_and_primitive(point(i), hint);
    const Eigen::Vector3d p = points.row(i).transpose(), c(hint.first.x(), hint.first.y(), hint.first.z());
    const auto f = static_cast<Eigen::Index>(hint.second - m.triangles.begin());
    const double dist = (p - c).norm();
    d[static_cast<std::size_t>(i)] = (p - c).dot(m.pseudo_normal(f, c)) < 0 ? -dist : dist;
  }
  return d;
}

Eigen::Vector3d SignedDistance::lower() const { return impl_->lo; }
Eigen::Vector3d SignedDistance::upper() const { return impl_->hi; }

}  // namespace arthro::mesh
