#include "sim/model.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "common/error.h"
#include "sim/mass_properties.h"

namespace arthro::sim {

double TimeProfile::at(double t, double empty_value) const {
  if (points.empty()) return empty_value;
  if (t <= points.front().first) return points.front().second;
  if (t >= points.back().first) return points.back().second;
  const auto hi = std::upper_bound(points.begin(), points.end(), t, [](double x, const auto& p) { return x < p.first; });
  const auto lo = hi - 1;
  const double u = (t - lo->first) / (hi->first - lo->first);
  return lo->second + u * (hi->second - lo->second);
}

namespace {

class Checker {
 public:
  explicit Checker(std::string where) : where_(std::move(where)) {}
  void finite(const char* key, double v) const {
    if (!std::isfinite(v)) fail(key, v, "must be finite");
  }
  void positive(const char* key, double v) const {
    if (!(v > 0.0) || !std::isfinite(v)) fail(key, v, "must be positive");
  }
  void non_negative(const char* key, double v) const {
    if (!(v >= 0.0) || !std::isfinite(v)) fail(key, v, "must be >= 0");
  }
  void in_range(const char* key, double v, double lo, double hi) const {
    if (!(v >= lo && v <= hi)) {
      std::ostringstream why;
      why << "must be in [" << lo << ", " << hi << "]";
      fail(key, v, why.str());
    }
  }
  void finite(const char* key, const Eigen::Vector3d& v) const {
    if (!v.allFinite()) fail(key, v.norm(), "must be finite");
  }
  [[noreturn]] void fail(const char* key, double v, const std::string& why) const {
    std::ostringstream msg;
    msg << where_ << ": " << key << " = " << v << " " << why;
    throw InputError(msg.str());
  }

 private:
  std::string where_;
};

void check_profile(const Checker& c, const char* key, const TimeProfile& p, double lo, double hi) {
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    c.finite(key, p.points[i].first);
    c.in_range(key, p.points[i].second, lo, hi);
    if (i > 0 && !(p.points[i].first > p.points[i - 1].first)) c.fail(key, p.points[i].first, "times must increase");
  }
}

void check_attachment(const Model& m, const Checker& c, const char* key, const Attachment& a) {
  if (a.body >= static_cast<int>(m.bodies.size())) c.fail(key, a.body, "names no body");
  c.finite(key, a.p_B);
}

}  // namespace

void check_model(const Model& m) {
  const Checker solver("solver");
  solver.positive("time_step_s", m.solver.time_step_s);
  if (m.solver.time_step_s > 0.05) solver.fail("time_step_s", m.solver.time_step_s, "is too large for contact (at most 0.05 s)");
  solver.in_range("iterations", m.solver.iterations, 1, 10000);
  solver.in_range("erp", m.solver.erp, 0.0, 1.0);
  solver.non_negative("restitution_velocity_threshold_m_per_s", m.solver.restitution_velocity_threshold_m_per_s);
  solver.in_range("length_scale", m.solver.length_scale, 1e-3, 1e3);
  solver.positive("max_kinetic_energy_J", m.solver.max_kinetic_energy_J);
  solver.non_negative("split_impulse_penetration_threshold_m", std::abs(m.solver.split_impulse_penetration_threshold_m));
  Checker("model").finite("gravity_m_per_s2", m.gravity_W);

  for (std::size_t i = 0; i < m.bodies.size(); ++i) {
    const Body& b = m.bodies[i];
    const Checker c("bodies[" + std::to_string(i) + "] '" + b.name + "'");
    for (std::size_t j = 0; j < i; ++j)
      if (m.bodies[j].name == b.name) c.fail("name", static_cast<double>(j), "repeats the name of an earlier body");
    c.in_range("restitution", b.material.restitution, 0.0, 1.0);
    c.non_negative("friction", b.material.friction);
    c.non_negative("contact_stiffness_N_per_m", b.material.contact_stiffness_N_per_m);
    c.non_negative("contact_damping_Ns_per_m", b.material.contact_damping_Ns_per_m);
    // Split impulse recovers penetration outside the spring-damper, so a soft contact would not
    // settle at m g / k (measured 2.4 to 4.3 times deeper); the two cannot be combined.
    if (b.material.contact_stiffness_N_per_m > 0 && m.solver.split_impulse)
      c.fail("contact_stiffness_N_per_m", b.material.contact_stiffness_N_per_m, "needs solver split_impulse off (split impulse bypasses the contact spring)");
    c.in_range("linear_damping", b.linear_damping, 0.0, 0.999999);
    c.in_range("angular_damping", b.angular_damping, 0.0, 0.999999);
    c.non_negative("margin_m", b.shape.margin_m);
    c.finite("position_m", b.X_WB.translation());
    if (!b.X_WB.linear().allFinite() || std::abs(b.X_WB.linear().determinant() - 1.0) > 1e-6)
      c.fail("orientation", b.X_WB.linear().determinant(), "is not a rotation (determinant must be 1)");
    const Shape& s = b.shape;
    switch (s.kind) {
      case ShapeKind::sphere: c.positive("radius_m", s.radius_m); break;
      case ShapeKind::box:
        for (int k = 0; k < 3; ++k) c.positive("half_extents_m", s.half_extents_m[k]);
        break;
      case ShapeKind::cylinder:
        c.positive("radius_m", s.radius_m);
        c.positive("half_height_m", s.half_extents_m.z());
        break;
      case ShapeKind::plane:
        if (!b.fixed) c.fail("fixed", 0, "a plane can only be a fixed body");
        c.positive("normal", s.normal.norm());
        c.finite("offset_m", s.offset_m);
        break;
      case ShapeKind::mesh:
        if (!b.fixed) c.fail("fixed", 0, "a concave mesh can only collide as a fixed body; use sphere_shell or convex_decomposition");
        if (s.mesh.empty()) c.fail("mesh.faces", 0, "must not be empty");
        if (!s.mesh.V.allFinite()) c.fail("mesh.vertices", NAN, "must be finite");
        break;
      case ShapeKind::sphere_shell:
        c.positive("radius_m", s.radius_m);
        if (s.centres_B.rows() == 0) c.fail("centres", 0, "a sphere shell needs at least one sphere");
        if (!s.centres_B.allFinite()) c.fail("centres", NAN, "must be finite");
        break;
      case ShapeKind::convex_decomposition:
        if (s.mesh.empty()) c.fail("mesh.faces", 0, "must not be empty");
        c.in_range("clusters", s.clusters, 1, 1000);
        c.positive("concavity_m", s.concavity_m);
        break;
    }
    if (b.fixed) continue;
    c.positive("mass_kg", b.mass_kg);
    c.finite("com_m", b.p_B_com);
    c.finite("velocity_m_per_s", b.v_W_com);
    c.finite("angular_velocity_rad_per_s", b.w_W);
    const Eigen::Matrix3d I = b.I_com_B;
    if (!I.allFinite() || (I - I.transpose()).norm() > 1e-9 * std::max(1e-30, I.norm())) c.fail("inertia_kg_m2", I.norm(), "must be a finite symmetric tensor");
    const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
    if (!(eig.minCoeff() > 0.0)) c.fail("inertia_kg_m2", eig.minCoeff(), "must be positive definite (smallest principal moment)");
    // Triangle inequality of principal moments: any real mass distribution satisfies it.
    if (eig(0) + eig(1) < eig(2) * (1 - 1e-9)) c.fail("inertia_kg_m2", eig(2), "principal moments violate I1 + I2 >= I3: no body has this inertia");
  }

  for (std::size_t i = 0; i < m.tissues.size(); ++i) {
    const Tissue& t = m.tissues[i];
    const Checker c("tissues[" + std::to_string(i) + "] '" + t.name + "'");
    check_attachment(m, c, "origin.body", t.origin);
    check_attachment(m, c, "insertion.body", t.insertion);
    for (const Attachment& v : t.via) check_attachment(m, c, "via.body", v);
    c.in_range("nodes", t.nodes, 0, 10000);
    c.non_negative("stiffness_N_per_m", t.stiffness_N_per_m);
    c.non_negative("slack_length_m", t.slack_length_m);
    c.non_negative("toe_strain", t.toe_strain);
    c.non_negative("damping_Ns_per_m", t.damping_Ns_per_m);
    c.non_negative("max_isometric_force_N", t.max_isometric_force_N);
    c.non_negative("node_friction", t.node_friction);
    c.in_range("node_damping", t.node_damping, 0.0, 0.999999);
    c.non_negative("overstretch_limit", t.overstretch_limit);
    c.non_negative("chain_spacing_N_per_m", t.chain_spacing_N_per_m);
    c.non_negative("chain_regularisation_N_per_m", t.chain_regularisation_N_per_m);
    if (t.overstretch_limit > 0.0 && t.overstretch_limit < 1.0) c.fail("overstretch_limit", t.overstretch_limit, "must be 0 (none) or >= 1");
    if (t.nodes > 0) {
      c.positive("node_radius_m", t.node_radius_m);
      c.positive("node_mass_kg", t.node_mass_kg);
    }
    if (t.nodes > 0) {
      // Springs are integrated explicitly (semi-implicit Euler): the chain's fastest mode,
      // 2 sqrt(k_seg / m), and its damping, 2 c_seg / m, must stay well inside the step's
      // stability limit (omega h < 2), or the run blows up a few steps in.
      const double segments = t.nodes + 1.0;
      // (The whole-length law's elastic part is softer per node than the segments' own, its
      // spacing and regularisation springs add to it.)
      const double k = t.stiffness_N_per_m * segments + (t.whole_length ? t.chain_spacing_N_per_m + t.chain_regularisation_N_per_m : 0.0);
      const double cd = t.damping_Ns_per_m * segments;
      const double rate = 2.0 * std::sqrt(k / t.node_mass_kg) + 2.0 * cd / t.node_mass_kg;
      const double limit = 1.8 / rate;
      if (m.solver.time_step_s > limit) {
        std::ostringstream why;
        why << "is too light for its springs at time_step_s = " << m.solver.time_step_s << " (segment stiffness " << k << " N/m, damping " << cd
            << " N s/m): stable needs time_step_s <= " << limit << ", or heavier nodes, or fewer of them";
        c.fail("node_mass_kg", t.node_mass_kg, why.str());
      }
    }
    check_profile(c, "activation", t.activation, 0.0, 1.0);
    if (t.kind == TissueKind::ligament && !t.activation.points.empty()) c.fail("activation", t.activation.points.size(), "a ligament is passive");
  }

  for (std::size_t i = 0; i < m.loads.size(); ++i) {
    const Load& l = m.loads[i];
    const Checker c("loads[" + std::to_string(i) + "]");
    if (l.body < 0 || l.body >= static_cast<int>(m.bodies.size())) c.fail("body", l.body, "names no body");
    if (m.bodies[l.body].fixed) c.fail("body", l.body, "is fixed; a load on it does nothing");
    c.finite("force_N", l.force_N);
    c.finite("torque_Nm", l.torque_Nm);
    c.finite("point_m", l.p_B);
    check_profile(c, "profile", l.profile, -1e12, 1e12);
  }
  for (std::size_t i = 0; i < m.no_collision.size(); ++i) {
    const Checker c("no_collision[" + std::to_string(i) + "]");
    const auto [a, b] = m.no_collision[i];
    const int n = static_cast<int>(m.bodies.size());
    if (a < 0 || a >= n) c.fail("first", a, "names no body");
    if (b < 0 || b >= n || b == a) c.fail("second", b, "names no other body");
  }
  for (std::size_t i = 0; i < m.force_fields.size(); ++i)
    if (!m.force_fields[i]) Checker("force_fields[" + std::to_string(i) + "]").fail("field", 0, "is null");
}

Body body_from_mesh(std::string name, const TriMesh& mesh_B, double density, Shape shape) {
  const MassProperties mp = mass_properties(mesh_B, density, "body '" + name + "'");
  Body b;
  b.name = std::move(name);
  b.shape = std::move(shape);
  b.mass_kg = mp.mass_kg;
  b.p_B_com = mp.p_com;
  b.I_com_B = mp.I_com;
  return b;
}

Shape sphere_shell(const TriMesh& mesh_B, double radius_m, double spacing_m) {
  Shape s;
  s.kind = ShapeKind::sphere_shell;
  s.radius_m = radius_m;
  std::vector<Eigen::Vector3d> kept;
  const double min_d2 = spacing_m * spacing_m;
  for (Eigen::Index v = 0; v < mesh_B.num_vertices(); ++v) {
    const Eigen::Vector3d p = mesh_B.V.row(v).transpose();
    bool near = false;
    if (spacing_m > 0.0)
      for (const auto& q : kept)
        if ((p - q).squaredNorm() < min_d2) {
          near = true;
          break;
        }
    if (!near) kept.push_back(p);
  }
  s.centres_B.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (std::size_t i = 0; i < kept.size(); ++i) s.centres_B.row(static_cast<Eigen::Index>(i)) = kept[i].transpose();
  return s;
}

std::vector<Eigen::Vector3d> initial_path(const Model& model, const Tissue& t) {
  auto world = [&](const Attachment& a) { return a.body < 0 ? a.p_B : Eigen::Vector3d(model.bodies[static_cast<std::size_t>(a.body)].X_WB * a.p_B); };
  std::vector<Eigen::Vector3d> path{world(t.origin)};
  for (const Attachment& v : t.via) path.push_back(world(v));
  path.push_back(world(t.insertion));
  return path;
}

std::vector<Eigen::Vector3d> initial_chain(const Model& model, const Tissue& t) {
  const std::vector<Eigen::Vector3d> path = initial_path(model, t);
  std::vector<double> along(path.size(), 0.0);
  for (std::size_t i = 1; i < path.size(); ++i) along[i] = along[i - 1] + (path[i] - path[i - 1]).norm();
  std::vector<Eigen::Vector3d> nodes;
  std::size_t seg = 1;
  for (int n = 0; n < t.nodes; ++n) {
    const double d = along.back() * (n + 1) / (t.nodes + 1);
    while (seg + 1 < path.size() && along[seg] < d) ++seg;
    const double len = along[seg] - along[seg - 1];
    const double u = len > 0 ? (d - along[seg - 1]) / len : 0.0;
    nodes.push_back(path[seg - 1] + u * (path[seg] - path[seg - 1]));
  }
  return nodes;
}

ShellFidelity shell_fidelity(const Eigen::MatrixX3d& points, const Eigen::MatrixX3d& normals, const Eigen::MatrixX3d& centres, double radius_m, double thickness_m) {
  ShellFidelity out;
  out.points = static_cast<int>(points.rows());
  if (points.rows() == 0 || centres.rows() == 0 || !(radius_m > 0)) return out;
  // Spheres hashed in cells of one diameter: a sphere over p has its centre within a diameter
  // (the shell's spheres sit on or below the surface).
  const double cell = 2.0 * radius_m;
  auto key = [&](const Eigen::Vector3d& x) {
    return Eigen::Vector3i(static_cast<int>(std::floor(x.x() / cell)), static_cast<int>(std::floor(x.y() / cell)), static_cast<int>(std::floor(x.z() / cell)));
  };
  auto pack = [](const Eigen::Vector3i& k) {
    return (static_cast<std::int64_t>(k.x()) * 73856093) ^ (static_cast<std::int64_t>(k.y()) * 19349663) ^ (static_cast<std::int64_t>(k.z()) * 83492791);
  };
  std::unordered_map<std::int64_t, std::vector<Eigen::Index>> grid;
  for (Eigen::Index c = 0; c < centres.rows(); ++c) grid[pack(key(centres.row(c).transpose()))].push_back(c);
  std::vector<double> dev;
  dev.reserve(static_cast<std::size_t>(points.rows()));
  int uncovered = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose(), n = normals.row(i).transpose().normalized();
    const Eigen::Vector3i k = key(p);
    double height = -std::numeric_limits<double>::infinity();
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(pack(k + Eigen::Vector3i(dx, dy, dz)));
          if (it == grid.end()) continue;
          for (Eigen::Index c : it->second) {
            // The line p + t n meets the sphere where |d - t n| = r, d = centre - p: the far root.
            const Eigen::Vector3d d = centres.row(c).transpose() - p;
            // The cells are hashed: a far cell can share a neighbour's key. Only spheres within
            // a diameter count (a far one, across the bone, made a valley of its depth).
            if (d.squaredNorm() > cell * cell) continue;
            const double along = d.dot(n), lateral2 = d.squaredNorm() - along * along;
            if (lateral2 > radius_m * radius_m) continue;
            height = std::max(height, along + std::sqrt(radius_m * radius_m - lateral2));
          }
        }
    if (!std::isfinite(height)) {
      ++uncovered;
      continue;
    }
    const double e = height - thickness_m;
    out.deepest_valley_m = std::max(out.deepest_valley_m, -e);
    out.highest_bump_m = std::max(out.highest_bump_m, e);
    dev.push_back(std::abs(e));
  }
  out.uncovered_fraction = static_cast<double>(uncovered) / static_cast<double>(points.rows());
  if (!dev.empty()) {
    std::sort(dev.begin(), dev.end());
    double sum = 0;
    for (double v : dev) sum += v;
    out.mean_abs_m = sum / static_cast<double>(dev.size());
    out.p99_abs_m = dev[std::min(dev.size() - 1, static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(dev.size()))) - 1)];
    out.max_abs_m = dev.back();
  }
  return out;
}

}  // namespace arthro::sim
