#pragma once
// A joint's articular contact as an elastic foundation (sim/contact_law.h), shared by both joint
// models: each moving bone's samples (area-weighted points of its contact mesh, dense on the
// articular region and sparse on the shaft) press against the other bones' smooth signed-distance
// fields (sim/distance_field.h) and the bulk cylinders, under the law of the two cartilage
// layers. The equilibrium model takes the energy's derivatives from it; the dynamic model
// applies its pressures as forces through the engine (ElasticContactField below), so the two
// models differ only in how they solve.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "sim/contact_law.h"
#include "sim/distance_field.h"
#include "sim/joint.h"
#include "sim/model.h"

namespace arthro::sim {

/// A point of a moving bone's surface [m, body frame] and the area it stands for [m^2].
struct ContactSample {
  Eigen::Vector3d p;
  double area_m2;
};

/// Samples of bone a against the surface of b (b < 0: the bulk cylinder -b - 1) under `law`.
struct ContactPair {
  int a, b;
  ContactLaw law;
};

/// A pair's pressures summed into the one contact point a state reports for it: the resultant
/// force, the centre of pressure (weighted as the caller says) and the deepest overlap.
struct PressureSum {
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
  double weight = 0.0, deepest = 0.0;
  int touching = 0;
  void add(const Eigen::Vector3d& x_W, const Eigen::Vector3d& f_W, double w, double overlap) {
    force += f_W;
    centre += w * x_W;
    weight += w;
    deepest = overlap > deepest ? overlap : deepest;
    ++touching;
  }
  ContactPoint point(int body_a, int body_b) const;
};

/// A bulk cylinder (world frame [m]): flat ends at `from` and `to`, as Bullet's cylinder.
struct ContactBulk {
  Eigen::Vector3d from, to;
  double radius;
};

/// The signed distance from y [m] to the bulk cylinder's surface (negative inside), with its
/// gradient and, where the nearest point is on the side or the rim, its Hessian.
DistanceField::Sample bulk_surface(const ContactBulk& bulk, const Eigen::Vector3d& y);

/// Per bone, what a wrapping chain's nodes need of its field (ArticularContact's field_band_m):
/// the largest node radius on every bone tissue touches whose surface is closed (an open test
/// shape's signed distance has no inside), 0 on the others; all 0 when no tissue has nodes.
std::vector<double> node_bands(const Joint& joint);

class ArticularContact {
 public:
  /// Every moving bone against every fixed bone, every earlier moving bone (each pair of moving
  /// bones once) and the bulk. A field is built for each bone a sample can touch, covering its
  /// layers' summed thickness and at least `field_band_m[bone]` (when given: what else presses
  /// on it, the equilibrium model's wrapping nodes). InputError for a moving bone without a
  /// contact mesh or articular samples, or a cartilage layer the law cannot take.
  explicit ArticularContact(const Joint& joint, const std::vector<double>& field_band_m = {});
  ~ArticularContact();
  ArticularContact(ArticularContact&&) noexcept;

  const std::vector<ContactPair>& pairs() const { return pairs_; }
  const std::vector<ContactSample>& samples(int body) const { return samples_[static_cast<std::size_t>(body)]; }
  /// The body's field (null when nothing touches it).
  const DistanceField* field(int body) const { return fields_[static_cast<std::size_t>(body)].get(); }
  std::shared_ptr<const DistanceField> shared_field(int body) const { return fields_[static_cast<std::size_t>(body)]; }
  int num_bones() const { return static_cast<int>(fields_.size()); }
  /// The joint's body index of the pair's surface: its bone, or its bulk cylinder (the joint's
  /// bodies are its bones in spec order, then its bulk cylinders).
  int body_of(const ContactPair& pair) const { return pair.b >= 0 ? pair.b : num_bones() - pair.b - 1; }

  /// The surface of the pair's b at y (b's body frame; the world for a bulk cylinder).
  DistanceField::Sample surface(const ContactPair& pair, const Eigen::Vector3d& y) const;
  /// Whether sample `sample` of pair `pair`, now at y (as in surface()), certainly does not
  /// touch, from where it was when last looked at: the surface's value cannot have dropped
  /// below the layers' thickness since (the field is DistanceField::kLipschitz-Lipschitz; half
  /// a grid spacing spare for the field's approximation of the distance), or y is in a far
  /// brick of the field (DistanceField::lower_bound), which it then remembers. Skipping a sample that cannot touch changes no
  /// sum: the contact's value and derivatives are the same, only cheaper, from one solver
  /// iteration to the next. Evaluate with surface() and remember() the samples it keeps.
  bool cannot_touch(std::size_t pair, std::size_t sample, const Eigen::Vector3d& y) const;
  void remember(std::size_t pair, std::size_t sample, const Eigen::Vector3d& y, double value) const;

  /// The same contact with its own memory of which samples cannot touch (one copy per thread or
  /// engine), over the same fields (thread-safe, shared with their bricks).
  ArticularContact copy() const;

 private:
  ArticularContact() = default;
  std::vector<std::vector<ContactSample>> samples_;   // per bone
  std::vector<std::shared_ptr<const DistanceField>> fields_;  // per bone
  std::vector<ContactPair> pairs_;
  std::vector<ContactBulk> bulks_;
  struct Seen {
    Eigen::Vector3d y;
    double clear_squared;  // the sample cannot touch while it stays closer to y than the root of this
  };
  void reset_memo();
  mutable std::vector<std::vector<Seen>> seen_;  // per pair, per sample of its a
  std::vector<double> spare_;                    // per pair: the field's approximation allowance
};

/// The elastic-foundation contact as the dynamic model's contact force: at each state, every
/// touching sample pushes both bones apart along the field's normal with its pressure plus a
/// Kelvin-Voigt damping, p(d) + tau dp/dd dd/dt, never pulling (tau [s]: the layer's
/// relaxation time; 0: purely elastic). At rest (dd/dt = 0) it is the equilibrium model's law.
/// Reports one contact point per touching pair of bones, as the equilibrium model's state does.
class ElasticContactField : public ForceField {
 public:
  /// The joint's bodies: its bones in spec order, then its bulk cylinders.
  ElasticContactField(ArticularContact contact, double damping_s);
  void add(const Model& model, const State& state, std::vector<BodyWrench>& wrenches, std::vector<ContactPoint>& contacts) override;
  std::unique_ptr<ForceField> clone() const override;

 private:
  ArticularContact contact_;
  double damping_s_ = 0.0;
};

}  // namespace arthro::sim
