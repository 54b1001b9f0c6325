#include "mesh/implant/install.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "common/error.h"
#include "mesh/boolean.h"
#include "mesh/internal/hash.h"
#include "mesh/shapes.h"
#include "mesh/topology.h"

namespace arthro::mesh::implant {

Placement placement_from_axes(const Eigen::Vector3d& origin_B, const Eigen::Vector3d& x_B, const Eigen::Vector3d& y_B,
                              const Eigen::Vector3d& z_B) {
  if (!origin_B.allFinite() || !x_B.allFinite() || !y_B.allFinite() || !z_B.allFinite())
    throw InputError("implant placement: the origin and axes must be finite");
  const Eigen::Vector3d x = x_B.normalized();
  Eigen::Vector3d y = y_B - y_B.dot(x) * x;
  if (!(x_B.norm() > 1e-12) || !(y.norm() > 0.1 * y_B.norm()) || !(y_B.norm() > 1e-12))
    throw InputError("implant placement: the x and y directions are zero or nearly parallel");
  y.normalize();
  Eigen::Vector3d z = x.cross(y);
  const double side = z.dot(z_B);
  if (!(std::abs(side) > 0.1 * z_B.norm()) || !(z_B.norm() > 1e-12))
    throw InputError("implant placement: the z direction is zero or lies in the x-y plane");
  if (side < 0) z = -z;
  Placement p;
  p.A_BI.col(0) = x;
  p.A_BI.col(1) = y;
  p.A_BI.col(2) = z;
  p.p_BI = origin_B;
  return p;
}

TriMesh place(const TriMesh& mesh_I, const Placement& placement) {
  TriMesh out = mesh_I;
  out.V = (mesh_I.V * placement.A_BI.transpose()).rowwise() + placement.p_BI.transpose();
  if (placement.mirrored()) out.F.col(1).swap(out.F.col(2));
  return out;
}

namespace {

// The two booleans on `bone_B` with the implant and resection solid already placed.
Installation install_made(const TriMesh& bone_B, const std::string& bone_name, const Family& family, TriMesh implant, const TriMesh& cut) {
  Installation out;
  out.implant = std::move(implant);
  const TriMesh resected = boolean(bone_B, cut, BooleanOp::difference, "resecting " + bone_name + " for the " + family.name() + " implant");
  out.bone = canonical_order(boolean(resected, out.implant, BooleanOp::union_, "joining the " + family.name() + " implant to " + bone_name));
  out.implant_volume_m3 = signed_volume(out.implant);
  out.resected_volume_m3 = signed_volume(bone_B) - signed_volume(resected);
  return out;
}

// A vertex this close to one of the box's planes lies on it: the booleans place the split's
// vertices on the planes to rounding (1e-16 m here), and no vertex of the bone is let nearer
// than 1e-6 m to them.
constexpr double kOnPlaneM = 1e-9;

// Faces with all three vertices on one plane of the box: the box's own faces in a boolean's
// result (a face of the bone that the box cuts keeps a vertex off the plane).
std::vector<bool> box_faces(const TriMesh& m, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::vector<bool> out(static_cast<std::size_t>(m.num_faces()), false);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int a = 0; a < 3 && !out[static_cast<std::size_t>(f)]; ++a)
      for (const double plane : {lo[a], hi[a]}) {
        bool on = true;
        for (int k = 0; k < 3 && on; ++k) on = std::abs(m.V(m.F(f, k), a) - plane) < kOnPlaneM;
        if (on) out[static_cast<std::size_t>(f)] = true;
      }
  return out;
}

// `a`'s faces not in drop_a with `b`'s faces not in drop_b: two surfaces open where their
// dropped faces were, joined along that boundary. The vertices of the boundary (those of a kept
// face that a dropped face also has) at the same position, bit for bit, in both become one;
// every other vertex stays itself (a boolean may leave two vertices at one rounded position).
TriMesh join(const TriMesh& a, const std::vector<bool>& drop_a, const TriMesh& b, const std::vector<bool>& drop_b) {
  using Key = std::array<double, 3>;
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::uint64_t h = internal::kHashSeed;
      for (const double c : k) h = internal::hash_mix(h, c);
      return static_cast<std::size_t>(h);
    }
  };
  // -0 and +0 are one position (Key's == says so; the hash must too).
  const auto key = [](const TriMesh& m, Eigen::Index v) { return Key{m.V(v, 0) + 0.0, m.V(v, 1) + 0.0, m.V(v, 2) + 0.0}; };
  std::unordered_map<Key, int, Hash> boundary;
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  for (const auto& [m, drop] : {std::pair<const TriMesh*, const std::vector<bool>*>{&a, &drop_a}, {&b, &drop_b}}) {
    const auto nv = static_cast<std::size_t>(m->num_vertices());
    std::vector<char> in_dropped(nv, 0);
    for (Eigen::Index f = 0; f < m->num_faces(); ++f)
      if ((*drop)[static_cast<std::size_t>(f)])
        for (int k = 0; k < 3; ++k) in_dropped[static_cast<std::size_t>(m->F(f, k))] = 1;
    std::vector<int> map(nv, -1);
    for (Eigen::Index f = 0; f < m->num_faces(); ++f) {
      if ((*drop)[static_cast<std::size_t>(f)]) continue;
      Eigen::Vector3i face;
      for (int k = 0; k < 3; ++k) {
        const int v = m->F(f, k);
        int& to = map[static_cast<std::size_t>(v)];
        if (to < 0) {
          to = static_cast<int>(V.size());
          if (in_dropped[static_cast<std::size_t>(v)]) {
            const auto [it, fresh] = boundary.emplace(key(*m, v), to);
            if (!fresh) to = it->second;
          }
          if (to == static_cast<int>(V.size())) V.push_back(m->V.row(v).transpose());
        }
        face[k] = to;
      }
      F.push_back(face);
    }
  }
  TriMesh out;
  out.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  out.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i) out.V.row(static_cast<Eigen::Index>(i)) = V[i].transpose();
  for (std::size_t i = 0; i < F.size(); ++i) out.F.row(static_cast<Eigen::Index>(i)) = F[i].transpose();
  return out;
}

bool inside(const TriMesh& m, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  if (m.num_vertices() == 0) return false;
  const Eigen::Vector3d m_lo = m.V.colwise().minCoeff().transpose(), m_hi = m.V.colwise().maxCoeff().transpose();
  return (m_lo.array() > lo.array()).all() && (m_hi.array() < hi.array()).all();
}

}  // namespace

Region reach(const Family& family, const std::vector<double>& values, const Placement& placement, const MakeOptions& options, double margin_m) {
  const TriMesh cut = place(family.resection(values, options), placement);
  const TriMesh implant = place(family.make(values, options), placement);
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(margin_m);
  return {cut.V.colwise().minCoeff().transpose().cwiseMin(implant.V.colwise().minCoeff().transpose()) - margin,
          cut.V.colwise().maxCoeff().transpose().cwiseMax(implant.V.colwise().maxCoeff().transpose()) + margin};
}

Installation install(const TriMesh& bone_B, const std::string& bone_name, const Family& family, const std::vector<double>& values,
                     const Placement& placement, const MakeOptions& options) {
  return install_made(bone_B, bone_name, family, place(family.make(values, options), placement), place(family.resection(values, options), placement));
}

RegionInstaller::RegionInstaller(std::shared_ptr<const TriMesh> bone_B, std::string bone_name, const Eigen::Vector3d& lo_B, const Eigen::Vector3d& hi_B,
                                 double clearance_m)
    : bone_(std::move(bone_B)), name_(std::move(bone_name)), lo_(lo_B), hi_(hi_B), clearance_(clearance_m) {
  if (!bone_) throw std::logic_error("RegionInstaller: no bone");
  if (!lo_.allFinite() || !hi_.allFinite() || !(lo_.array() < hi_.array()).all() || !(clearance_m >= 0))
    throw InputError("installing on " + name_ + ": the region must be a finite box with lo < hi and a clearance >= 0");
  // No vertex of the bone on (or within 1e-6 m of) a plane of the box: move such a plane outwards.
  for (int a = 0; a < 3; ++a)
    for (const int side : {0, 1}) {
      double& plane = side == 0 ? lo_[a] : hi_[a];
      for (int tries = 0; tries < 100 && ((bone_->V.col(a).array() - plane).abs() < 1e-6).any(); ++tries) plane += side == 0 ? -1e-5 : 1e-5;
    }
  const TriMesh region = box(lo_, hi_);
  inside_ = boolean(*bone_, region, BooleanOp::intersection, "the part of " + name_ + " around the implant");
  if (inside_.num_faces() == 0) throw ProcessError("installing on " + name_ + ": the implant's region does not meet the bone");
  outside_ = boolean(*bone_, region, BooleanOp::difference, "the part of " + name_ + " away from the implant");
  outside_box_ = box_faces(outside_, lo_, hi_);
  // The whole bone again from the two parts without the box's faces: check that they close up
  // edge to edge, to the bone's volume, before relying on it.
  const TriMesh whole = join(inside_, box_faces(inside_, lo_, hi_), outside_, outside_box_);
  if (!topology(whole).closed_manifold())
    problem_ = "the bone split along the region's box does not join back into a closed surface";
  else if (std::abs(signed_volume(whole) - signed_volume(*bone_)) > 1e-9 * std::abs(signed_volume(*bone_)))
    problem_ = "the bone split along the region's box does not join back to the bone's volume";
  inside_volume_m3_ = signed_volume(inside_);
}

Installation RegionInstaller::install(const Family& family, const std::vector<double>& values, const Placement& placement, const MakeOptions& options) const {
  TriMesh implant = place(family.make(values, options), placement);
  TriMesh cut = place(family.resection(values, options), placement);
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(clearance_);
  if (!problem_.empty() || !inside(implant, lo_ + margin, hi_ - margin) || !inside(cut, lo_ + margin, hi_ - margin))
    return install_made(*bone_, name_, family, std::move(implant), cut);
  Installation out;
  out.implant = std::move(implant);
  out.in_region = true;
  const TriMesh resected = boolean(inside_, cut, BooleanOp::difference, "resecting " + name_ + " for the " + family.name() + " implant");
  const TriMesh joined = boolean(resected, out.implant, BooleanOp::union_, "joining the " + family.name() + " implant to " + name_);
  // Neither solid reaches the box's faces, so the booleans left them as they were: drop them
  // and join the part outside back along the split (checked: a surface that does not close
  // up is installed on the whole bone instead).
  TriMesh bone = join(joined, box_faces(joined, lo_, hi_), outside_, outside_box_);
  if (!topology(bone).closed_manifold()) return install_made(*bone_, name_, family, std::move(out.implant), cut);
  out.bone = canonical_order(bone);
  out.implant_volume_m3 = signed_volume(out.implant);
  out.resected_volume_m3 = inside_volume_m3_ - signed_volume(resected);
  return out;
}

}  // namespace arthro::mesh::implant
