#include "sim/articular_contact.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "common/error.h"
#include "mesh/normals.h"
#include "mesh/signed_distance.h"
#include "mesh/topology.h"

namespace arthro::sim {

namespace {

// Area-weighted vertices of `mesh` inside `inside`; with spacing > 0 thinned so kept samples are
// at least that far apart, each dropped vertex's area going to the first kept one near it.
std::vector<ContactSample> samples_of(const TriMesh& mesh, const std::function<bool(const Eigen::Vector3d&)>& inside, double spacing) {
  const std::vector<double> area = arthro::mesh::vertex_areas(mesh);
  std::vector<ContactSample> out;
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = mesh.V.row(v).transpose();
    if (!inside(p) || !(area[static_cast<std::size_t>(v)] > 0)) continue;
    bool merged = false;
    if (spacing > 0)
      for (ContactSample& s : out)
        if ((s.p - p).squaredNorm() < spacing * spacing) {
          s.area_m2 += area[static_cast<std::size_t>(v)];
          merged = true;
          break;
        }
    if (!merged) out.push_back({p, area[static_cast<std::size_t>(v)]});
  }
  return out;
}

}  // namespace

std::vector<double> node_bands(const Joint& joint) {
  const Model& model = joint.model;
  double radius = 0;
  for (const Tissue& t : model.tissues)
    if (t.nodes > 0) radius = std::max(radius, t.node_radius_m);
  std::vector<double> band(joint.spec.anatomy.bones.size(), 0.0);
  for (std::size_t b = 0; b < band.size() && radius > 0; ++b)
    if (model.bodies[b].touches_tissue && joint.surface_B[b] && mesh::topology(*joint.surface_B[b]).closed_manifold()) band[b] = radius;
  return band;
}

ArticularContact::ArticularContact(const Joint& joint, const std::vector<double>& field_band_m) {
  const JointSpec& spec = joint.spec;
  const std::size_t nb = spec.anatomy.bones.size();
  samples_.resize(nb);
  fields_.resize(nb);
  auto layer = [&](std::size_t i) {
    const BoneSpec& b = spec.anatomy.bones[i];
    return CartilageLayer{b.cartilage_m, b.cartilage_modulus_Pa, b.cartilage_poisson_ratio};
  };
  // The pair's contact law; a layer the law cannot take is named by its bone's keys.
  auto law_of = [&](std::size_t i, std::size_t j) {
    try {
      return contact_law(layer(i), layer(j), spec.equilibrium.contact_law);
    } catch (const InputError& e) {
      throw InputError("bones." + spec.anatomy.bones[i].name + " / bones." + spec.anatomy.bones[j].name +
                       " (cartilage_mm, cartilage_modulus_MPa, cartilage_poisson_ratio): " + e.what() +
                       "; elastic-foundation contact needs a cartilage layer on every bone that touches");
    }
  };
  std::vector<double> band(nb, 0.0);
  for (std::size_t b = 0; b < nb && b < field_band_m.size(); ++b) band[b] = field_band_m[b];
  for (const BulkSpec& bulk : spec.anatomy.bulk) bulks_.push_back({bulk.from_m, bulk.to_m, bulk.radius_m});
  for (const ContactBone& cb : contact_bones(spec, joint.distal)) {
    const std::size_t ua = cb.bone;
    const int a = static_cast<int>(ua);
    const BoneSpec& bs = spec.anatomy.bones[ua];
    if (!joint.contact_B[ua]) throw InputError("bones." + bs.name + ": a moving bone needs a surface mesh");
    const TriMesh& cm = *joint.contact_B[ua];
    std::vector<ContactSample> s = samples_of(cm, [&](const Eigen::Vector3d& p) { return bs.articular.contains(p); }, 0.0);
    if (!bs.shaft.spheres.empty()) {
      const std::vector<ContactSample> shaft =
          samples_of(cm, [&](const Eigen::Vector3d& p) { return bs.shaft.contains(p) && !bs.articular.contains(p); }, bs.shaft_spacing_m);
      s.insert(s.end(), shaft.begin(), shaft.end());
    }
    if (s.empty()) throw InputError("bones." + bs.name + ".articular_mm: no vertex of the contact mesh is inside the region");
    samples_[ua] = std::move(s);
    for (const std::size_t b : cb.against) {
      const ContactPair pr{a, static_cast<int>(b), law_of(ua, b)};
      band[b] = std::max(band[b], pr.law.h_m);
      pairs_.push_back(pr);
    }
    for (std::size_t k = 0; k < bulks_.size(); ++k) pairs_.push_back({a, -static_cast<int>(k) - 1, law_of(ua, ua)});
  }
  for (std::size_t b = 0; b < nb; ++b) {
    if (!(band[b] > 0)) continue;
    if (!joint.surface_B[b]) throw InputError("bones." + spec.anatomy.bones[b].name + ": no surface mesh for contact");
    const double spacing = spec.equilibrium.field_spacing_m;
    // The band leaves every stencil that reaches a far brick above the contact thickness: its
    // nodes are at most 3 sqrt(3) spacing apart and the distance is 1-Lipschitz (5.2 spacing).
    const double field_band = band[b] + 6.0 * spacing + 1e-4;
    // A bone built many times hands in its field, kept (with its bricks) from build to build.
    const BoneSpec& bs = spec.anatomy.bones[b];
    if (bs.derived && bs.derived->describes(bs, surfaces_model(spec))) {
      fields_[b] = bs.derived->field(spacing, field_band);
      continue;
    }
    // The builder's signed distance to the contact mesh, when that is the whole surface.
    std::shared_ptr<const mesh::SignedDistance> sd;
    const TriMesh& surface = *joint.surface_B[b];
    if (b < joint.contact_distance_B.size() && joint.contact_distance_B[b] && joint.contact_B[b] && joint.contact_B[b]->V == surface.V && joint.contact_B[b]->F == surface.F)
      sd = joint.contact_distance_B[b];
    else
      sd = std::make_shared<const mesh::SignedDistance>(surface);
    fields_[b] = std::make_shared<const DistanceField>(std::move(sd), spacing, field_band);
  }
  reset_memo();
}

void ArticularContact::reset_memo() {
  seen_.clear();
  spare_.clear();
  for (const ContactPair& pr : pairs_) {
    seen_.emplace_back(samples_[static_cast<std::size_t>(pr.a)].size(), Seen{Eigen::Vector3d::Zero(), -1.0});
    spare_.push_back(pr.b >= 0 ? 0.5 * fields_[static_cast<std::size_t>(pr.b)]->spacing_m() : 0.0);
  }
}

bool ArticularContact::cannot_touch(std::size_t pair, std::size_t sample, const Eigen::Vector3d& y) const {
  Seen& seen = seen_[pair][sample];
  if ((y - seen.y).squaredNorm() < seen.clear_squared) return true;
  const ContactPair& pr = pairs_[pair];
  if (pr.b < 0) return false;
  const double bound = fields_[static_cast<std::size_t>(pr.b)]->lower_bound(y);
  if (!(bound > pr.law.h_m)) return false;
  remember(pair, sample, y, bound);
  return true;
}

void ArticularContact::remember(std::size_t pair, std::size_t sample, const Eigen::Vector3d& y, double value) const {
  // value - L |y' - y| > h + spare while |y' - y| < (value - h - spare) / L.
  const double clear = (value - pairs_[pair].law.h_m - spare_[pair]) / DistanceField::kLipschitz;
  seen_[pair][sample] = {y, clear > 0 ? clear * clear : -1.0};
}

ArticularContact::~ArticularContact() = default;
ArticularContact::ArticularContact(ArticularContact&&) noexcept = default;

ArticularContact ArticularContact::copy() const {
  ArticularContact out;
  out.samples_ = samples_;
  out.pairs_ = pairs_;
  out.bulks_ = bulks_;
  out.fields_ = fields_;  // thread-safe: shared, with the bricks computed so far
  out.reset_memo();
  return out;
}

DistanceField::Sample ArticularContact::surface(const ContactPair& pr, const Eigen::Vector3d& y) const {
  if (pr.b >= 0) return fields_[static_cast<std::size_t>(pr.b)]->at(y, pr.law.h_m);
  return bulk_surface(bulks_[static_cast<std::size_t>(-pr.b - 1)], y);
}

DistanceField::Sample bulk_surface(const ContactBulk& bulk, const Eigen::Vector3d& y) {
  // Cylindrical coordinates about the axis: rho from it, z along it from the middle.
  const Eigen::Vector3d axis = bulk.to - bulk.from;
  const double length = axis.norm();
  const double half = 0.5 * length;
  const Eigen::Vector3d a = axis / length;
  const Eigen::Vector3d r = y - 0.5 * (bulk.from + bulk.to);
  const double z = r.dot(a);
  const Eigen::Vector3d radial = r - z * a;
  const double rho = radial.norm();
  const double side = rho - bulk.radius;           // > 0 outside the side's surface
  const double end = std::abs(z) - half;           // > 0 beyond an end's plane
  const Eigen::Vector3d a_end = z >= 0 ? a : Eigen::Vector3d(-a);
  DistanceField::Sample out;
  if (!(rho > 1e-12)) {                            // on the axis: the end planes' distance only
    out.value = end > side ? end : side;
    if (end >= side) out.gradient = a_end;
    return out;
  }
  const Eigen::Vector3d e_rho = radial / rho;
  const Eigen::Matrix3d around = Eigen::Matrix3d::Identity() - e_rho * e_rho.transpose() - a * a.transpose();
  if (side > 0 && end > 0) {
    // Nearest the rim circle: the distance in the (rho, z) plane, curved about the axis.
    out.value = std::hypot(side, end);
    const double u = side / out.value, w = end / out.value;
    out.gradient = u * e_rho + w * a_end;
    out.hessian = (e_rho * e_rho.transpose() + a * a.transpose() - out.gradient * out.gradient.transpose()) / out.value + (u / rho) * around;
  } else if (side >= end) {
    out.value = side;
    out.gradient = e_rho;
    out.hessian = around / rho;
  } else {
    out.value = end;
    out.gradient = a_end;
  }
  return out;
}

ContactPoint PressureSum::point(int body_a, int body_b) const {
  ContactPoint c;
  c.body_a = body_a;
  c.body_b = body_b;
  c.p_W = centre / weight;
  c.n_W = force.norm() > 0 ? Eigen::Vector3d(force.normalized()) : Eigen::Vector3d::UnitZ();
  c.penetration_m = deepest;
  c.force_N = force.norm();
  return c;
}

ElasticContactField::ElasticContactField(ArticularContact contact, double damping_s) : contact_(std::move(contact)), damping_s_(damping_s) {}

std::unique_ptr<ForceField> ElasticContactField::clone() const { return std::make_unique<ElasticContactField>(contact_.copy(), damping_s_); }

void ElasticContactField::add(const Model& model, const State& state, std::vector<BodyWrench>& wrenches, std::vector<ContactPoint>& contacts) {
  auto com_W = [&](int i) {
    return Eigen::Vector3d(state.bodies[static_cast<std::size_t>(i)].X_WB * model.bodies[static_cast<std::size_t>(i)].p_B_com);
  };
  // The velocity of the point x_W carried by body i.
  auto velocity = [&](int i, const Eigen::Vector3d& c_W, const Eigen::Vector3d& x_W) {
    const BodyState& bs = state.bodies[static_cast<std::size_t>(i)];
    return Eigen::Vector3d(bs.v_W_com + bs.w_W.cross(x_W - c_W));
  };
  for (std::size_t k = 0; k < contact_.pairs().size(); ++k) {
    const ContactPair& pr = contact_.pairs()[k];
    const int b = contact_.body_of(pr);
    const Eigen::Isometry3d& X_WA = state.bodies[static_cast<std::size_t>(pr.a)].X_WB;
    const Eigen::Isometry3d X_WS = pr.b >= 0 ? state.bodies[static_cast<std::size_t>(b)].X_WB : Eigen::Isometry3d::Identity();
    const Eigen::Isometry3d X_SA = X_WS.inverse() * X_WA;
    const Eigen::Vector3d ca = com_W(pr.a), cb = com_W(b);
    const bool b_moves = !model.bodies[static_cast<std::size_t>(b)].fixed;
    PressureSum sum;
    const std::vector<ContactSample>& samples = contact_.samples(pr.a);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const ContactSample& smp = samples[i];
      const Eigen::Vector3d y = X_SA * smp.p;
      if (contact_.cannot_touch(k, i, y)) continue;
      const DistanceField::Sample f = contact_.surface(pr, y);
      contact_.remember(k, i, y, f.value);
      const double overlap = pr.law.h_m - f.value;
      if (!(overlap > 0) || !(f.gradient.squaredNorm() > 0)) continue;
      // Out of b's surface: the field's own gradient, not normalised, so the force is exactly
      // minus the contact energy's gradient (the equilibrium model's).
      const Eigen::Vector3d n_W = X_WS.linear() * f.gradient;
      const Eigen::Vector3d x_W = X_WS * y;
      double p = pr.law.pressure_Pa(overlap);
      if (damping_s_ > 0) {
        // The overlap grows as a's point moves into b: dd/dt = -(v_a - v_b) . n.
        const Eigen::Vector3d v = velocity(pr.a, ca, x_W) - (b_moves ? velocity(b, cb, x_W) : Eigen::Vector3d::Zero());
        p += damping_s_ * pr.law.stiffness_Pa_per_m(overlap) * -v.dot(n_W);
      }
      if (!(p > 0)) continue;
      const Eigen::Vector3d f_W = smp.area_m2 * p * n_W;
      BodyWrench& wa = wrenches[static_cast<std::size_t>(pr.a)];
      wa.force_N += f_W;
      wa.torque_Nm += (x_W - ca).cross(f_W);
      if (b_moves) {
        BodyWrench& wb = wrenches[static_cast<std::size_t>(b)];
        wb.force_N -= f_W;
        wb.torque_Nm -= (x_W - cb).cross(f_W);
      }
      sum.add(x_W, f_W, f_W.norm(), overlap);
    }
    if (sum.touching > 0) contacts.push_back(sum.point(pr.a, b));
  }
}

}  // namespace arthro::sim
