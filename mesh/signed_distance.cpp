#include "mesh/signed_distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "common/error.h"
#include "common/nearest_on_triangle.h"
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
  // A feature's pseudo-normal, and whether a near-degenerate face (a sliver: height below kSliver
  // of its longest edge, as corefinement leaves along its intersection curves) takes part in it.
  // A sliver can fold over at the scale of rounding, and the angle it carries at its flat corner
  // then turns the pseudo-normal round: there the sign is taken from rays instead.
  struct FeatureNormal {
    Eigen::Vector3d n;
    bool fragile;
  };
  static constexpr double kSliver = 1e-3;
  Eigen::MatrixX3d face_normal, vertex_normal;
  std::map<std::pair<int, int>, FeatureNormal> edge_normal;  // sum of the two faces' normals
  std::vector<char> fragile_face, fragile_vertex;
  Eigen::Vector3d lo, hi;

  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> face_lo, face_hi;  // each face's axis-aligned bounds

  Eigen::Vector3d corner(Eigen::Index f, int k) const { return mesh.V.row(mesh.F(f, k)).transpose(); }

  Eigen::Vector3d nearest_on_face(Eigen::Index f, const Eigen::Vector3d& p) const {
    return nearest_on_triangle(corner(f, 0), corner(f, 1), corner(f, 2), p);
  }

  // Squared distance from p to face f's bounds: no point of the face is nearer.
  double box_distance_squared(Eigen::Index f, const Eigen::Vector3d& p) const {
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
      const double below = face_lo(f, k) - p[k], above = p[k] - face_hi(f, k);
      const double out = below > 0 ? below : above > 0 ? above : 0.0;
      sum += out * out;
    }
    return sum;
  }

  // The pseudo-normal of the feature of face f nearest to c: its vertex, its edge or itself.
  FeatureNormal pseudo_normal(Eigen::Index f, const Eigen::Vector3d& c) const {
    const FeatureNormal face{face_normal.row(f).transpose(), fragile_face[static_cast<std::size_t>(f)] != 0};
    const Eigen::Vector3d a = corner(f, 0), b = corner(f, 1), d = corner(f, 2);
    // Barycentric coordinates of c in (a, b, d).
    const Eigen::Vector3d e0 = b - a, e1 = d - a, r = c - a;
    const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1), d20 = r.dot(e0), d21 = r.dot(e1);
    const double den = d00 * d11 - d01 * d01;
    if (!(den > 0)) return {face.n, true};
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
      const auto vertex = mesh.F(f, one);
      return {vertex_normal.row(vertex).transpose(), fragile_vertex[static_cast<std::size_t>(vertex)] != 0};
    }
    if (zero == 1)
      for (int k = 0; k < 3; ++k)
        if (on_edge[k]) {
          int i = mesh.F(f, (k + 1) % 3), j = mesh.F(f, (k + 2) % 3);
          const auto it = edge_normal.find({std::min(i, j), std::max(i, j)});
          if (it != edge_normal.end()) return it->second;
        }
    return face;
  }

  // Inside by ray parity: the majority of three rays in fixed, generic directions (a ray that
  // grazes an edge or a vertex may count it twice; two rays rarely both do).
  bool inside_by_rays(const Eigen::Vector3d& p) const {
    static const Kernel::Vector_3 kDirections[3] = {{0.5377, 0.8239, 0.1786}, {-0.6912, 0.2271, 0.6860}, {0.1583, -0.7436, 0.6495}};
    int inside = 0;
    for (const auto& direction : kDirections) inside += tree.number_of_intersected_primitives(Kernel::Ray_3(Point(p.x(), p.y(), p.z()), direction)) % 2;
    return inside >= 2;
  }

  // The signed distance of p from its nearest surface point c on face f.
  double signed_from(const Eigen::Vector3d& p, const Eigen::Vector3d& c, Eigen::Index f) const {
    const double d = (p - c).norm();
    const FeatureNormal n = pseudo_normal(f, c);
    const bool inside = n.fragile ? inside_by_rays(p) : (p - c).dot(n.n) < 0;
    return inside ? -d : d;
  }

  double distance(const Eigen::Vector3d& p, Eigen::Vector3d* nearest = nullptr, Eigen::Index* face = nullptr) const {
    const auto [point, id] = tree.closest_point_and_primitive(Point(p.x(), p.y(), p.z()));
    const Eigen::Vector3d c(point.x(), point.y(), point.z());
    const auto f = static_cast<Eigen::Index>(id - triangles.begin());
    if (nearest) *nearest = c;
    if (face) *face = f;
    return signed_from(p, c, f);
  }
};

SignedDistance::SignedDistance(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (mesh.num_faces() == 0) throw InputError("signed distance: the mesh has no faces");
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.num_vertices()) throw InputError("signed distance: a face's vertex index is out of range");
  m.mesh = mesh;
  m.face_normal.setZero(mesh.num_faces(), 3);
  m.vertex_normal.setZero(mesh.num_vertices(), 3);
  m.fragile_face.assign(static_cast<std::size_t>(mesh.num_faces()), 0);
  m.fragile_vertex.assign(static_cast<std::size_t>(mesh.num_vertices()), 0);
  m.triangles.reserve(static_cast<std::size_t>(mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Vector3d p[3];
    for (int k = 0; k < 3; ++k) p[k] = m.corner(f, k);
    m.triangles.emplace_back(Point(p[0].x(), p[0].y(), p[0].z()), Point(p[1].x(), p[1].y(), p[1].z()), Point(p[2].x(), p[2].y(), p[2].z()));
    const Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
    const double longest = std::max({(p[1] - p[0]).squaredNorm(), (p[2] - p[1]).squaredNorm(), (p[0] - p[2]).squaredNorm()});
    if (!(n.norm() > Impl::kSliver * longest)) {  // twice the area against the longest edge squared: height / longest edge
      m.fragile_face[static_cast<std::size_t>(f)] = 1;
      for (int k = 0; k < 3; ++k) {
        const int i = mesh.F(f, k), j = mesh.F(f, (k + 1) % 3);
        m.fragile_vertex[static_cast<std::size_t>(i)] = 1;
        m.edge_normal.try_emplace({std::min(i, j), std::max(i, j)}, Impl::FeatureNormal{Eigen::Vector3d::Zero(), false}).first->second.fragile = true;
      }
    }
    if (!(n.norm() > 0)) continue;  // a degenerate face adds no normal
    const Eigen::Vector3d unit = n.normalized();
    m.face_normal.row(f) = unit.transpose();
    for (int k = 0; k < 3; ++k) {
      // Angle-weighted vertex normal.
      const Eigen::Vector3d u = (p[(k + 1) % 3] - p[k]).normalized(), w = (p[(k + 2) % 3] - p[k]).normalized();
      m.vertex_normal.row(mesh.F(f, k)) += std::acos(std::clamp(u.dot(w), -1.0, 1.0)) * unit.transpose();
      const int i = mesh.F(f, k), j = mesh.F(f, (k + 1) % 3);
      m.edge_normal.try_emplace({std::min(i, j), std::max(i, j)}, Impl::FeatureNormal{Eigen::Vector3d::Zero(), false}).first->second.n += unit;
    }
  }
  m.face_lo.resize(mesh.num_faces(), 3);
  m.face_hi.resize(mesh.num_faces(), 3);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const double x0 = mesh.V(mesh.F(f, 0), k), x1 = mesh.V(mesh.F(f, 1), k), x2 = mesh.V(mesh.F(f, 2), k);
      m.face_lo(f, k) = std::min({x0, x1, x2});
      m.face_hi(f, k) = std::max({x0, x1, x2});
    }
  m.tree.insert(m.triangles.begin(), m.triangles.end());
  m.tree.build();
  m.tree.accelerate_distance_queries();
  m.lo = mesh.V.colwise().minCoeff().transpose();
  m.hi = mesh.V.colwise().maxCoeff().transpose();
}

SignedDistance::~SignedDistance() = default;

double SignedDistance::operator()(const Eigen::Vector3d& p) const { return impl_->distance(p); }

double SignedDistance::operator()(const Eigen::Vector3d& p, Nearest& nearest) const { return impl_->distance(p, &nearest.point, &nearest.face); }

SignedDistance::Nearest SignedDistance::nearest(const Eigen::Vector3d& p) const {
  const auto [q, id] = impl_->tree.closest_point_and_primitive(Point(p.x(), p.y(), p.z()));
  return {Eigen::Vector3d(q.x(), q.y(), q.z()), static_cast<Eigen::Index>(id - impl_->triangles.begin())};
}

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
  // One tree query for the cluster's centre c, whose nearest surface point q bounds every
  // point's distance: |p - q|. The face nearest p lies within that of p, so inside the box
  // that holds every such ball: the faces meeting it are the only candidates.
  const Eigen::Vector3d lo = points.colwise().minCoeff().transpose(), hi = points.colwise().maxCoeff().transpose();
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const auto [q_point, q_id] = m.tree.closest_point_and_primitive(Point(centre.x(), centre.y(), centre.z()));
  const Eigen::Vector3d q(q_point.x(), q_point.y(), q_point.z());
  const auto q_face = static_cast<Eigen::Index>(q_id - m.triangles.begin());
  Eigen::Vector3d box_lo = lo, box_hi = hi;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose();
    const double r = (p - q).norm();
    box_lo = box_lo.cwiseMin(p - Eigen::Vector3d::Constant(r));
    box_hi = box_hi.cwiseMax(p + Eigen::Vector3d::Constant(r));
  }
  std::vector<Impl::Iterator> hits;
  m.tree.all_intersected_primitives(CGAL::Bbox_3(box_lo.x(), box_lo.y(), box_lo.z(), box_hi.x(), box_hi.y(), box_hi.z()), std::back_inserter(hits));
  // The candidates by their bounds' distance from the centre (ties by face index): a point r from
  // the centre is at least (that distance - r) from the face, so its search stops at the first
  // candidate farther than that from its best so far.
  struct Candidate {
    double from_centre;
    Eigen::Index face;
  };
  std::vector<Candidate> candidates;
  candidates.reserve(hits.size());
  for (const auto& it : hits) {
    const auto f = static_cast<Eigen::Index>(it - m.triangles.begin());
    if (f != q_face) candidates.push_back({std::sqrt(m.box_distance_squared(f, centre)), f});
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.from_centre < b.from_centre || (a.from_centre == b.from_centre && a.face < b.face); });
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose();
    const double r = (p - centre).norm();
    // Start from q's face (its point nearest p, no farther than q), then the other candidates.
    Eigen::Index best_face = q_face;
    Eigen::Vector3d best = m.nearest_on_face(q_face, p);
    if (!best.allFinite() || (p - best).squaredNorm() > (p - q).squaredNorm()) best = q;
    double best_squared = (p - best).squaredNorm();
    for (const Candidate& c : candidates) {
      const double reach = c.from_centre - r;
      if (reach > 0 && reach * reach >= best_squared) break;
      if (m.box_distance_squared(c.face, p) >= best_squared) continue;
      const Eigen::Vector3d x = m.nearest_on_face(c.face, p);
      const double squared = (p - x).squaredNorm();
      if (squared < best_squared) best_squared = squared, best = x, best_face = c.face;
    }
    d[static_cast<std::size_t>(i)] = m.signed_from(p, best, best_face);
  }
  return d;
}

Eigen::Vector3d SignedDistance::lower() const { return impl_->lo; }
Eigen::Vector3d SignedDistance::upper() const { return impl_->hi; }

}  // namespace arthro::mesh
