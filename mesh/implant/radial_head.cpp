// Radial head replacement: a cylindrical head with a spherical dish that articulates with the
// capitellum. Frame: z along the radius' long axis pointing proximal, the stem (not modelled)
// on the z axis below z = 0; the head's axis is offset by `stem_offset_mm` along +x.
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "mesh/implant/family.h"
#include "mesh/implant/revolve.h"

namespace arthro::mesh::implant {

namespace {

enum Index { kRadius, kHeight, kDishRadius, kDishFraction, kOffset, kCount };

class RadialHead final : public Family {
 public:
  std::string name() const override { return "radial_head"; }
  std::string description() const override { return "radial head replacement: cylindrical head with a spherical dish for the capitellum"; }
  std::vector<Parameter> parameters() const override {
    return {
        {"head_radius_mm", "mm", 11, 8, 14, "radius of the head"},
        {"head_height_mm", "mm", 10, 5, 16, "height of the head at its rim"},
        {"dish_radius_mm", "mm", 12.5, 8, 25, "radius of the spherical dish (about the capitellum's radius)"},
        {"dish_fraction", "1", 0.8, 0.4, 0.95, "radius of the dish's rim as a fraction of the head radius"},
        {"stem_offset_mm", "mm", 0, -3, 3, "offset of the head's axis from the stem axis (along x)"},
    };
  }

  static double depth(const std::vector<double>& v) {
    const double rim = v[kDishFraction] * v[kRadius];
    return v[kDishRadius] - std::sqrt(std::max(0.0, v[kDishRadius] * v[kDishRadius] - rim * rim));
  }

  void check(const std::vector<double>& v) const override {
    check_bounds(*this, v);
    const double rim = v[kDishFraction] * v[kRadius];
    if (v[kDishRadius] <= rim)
      throw InputError("radial_head: dish_radius_mm " + std::to_string(v[kDishRadius]) + " must exceed the dish rim radius " + std::to_string(rim) +
                       " mm (head_radius_mm x dish_fraction)");
    if (depth(v) > v[kHeight] - 2.0)
      throw InputError("radial_head: the dish is " + std::to_string(depth(v)) + " mm deep, leaving less than 2 mm of head_height_mm " +
                       std::to_string(v[kHeight]));
  }

  TriMesh make(const std::vector<double>& v, const MakeOptions& options) const override {
    check(v);
    const double edge = options.edge_m * 1e3;
    if (!(edge > 0.01) || edge > 5) throw InputError("radial_head: edge length " + std::to_string(edge) + " mm must be in (0.01, 5] mm");
    const double R = v[kRadius], H = v[kHeight], Rd = v[kDishRadius], rim = v[kDishFraction] * R;
    std::vector<Eigen::Vector2d> profile;
    // Top: the dish from the axis to its rim, then the flat rim, the side, and the bottom.
    const int n_dish = std::max(8, static_cast<int>(std::ceil(rim / edge)));
    for (int i = 0; i <= n_dish; ++i) {
      const double rho = rim * i / n_dish;
      profile.emplace_back(rho, H - depth(v) + (Rd - std::sqrt(Rd * Rd - rho * rho)));
    }
    const int n_rim = std::max(2, static_cast<int>(std::ceil((R - rim) / edge)));
    for (int i = 1; i <= n_rim; ++i) profile.emplace_back(rim + (R - rim) * i / n_rim, H);
    const int n_side = std::max(4, static_cast<int>(std::ceil(H / edge)));
    for (int i = 1; i <= n_side; ++i) profile.emplace_back(R, H - H * i / n_side);
    const int n_bottom = std::max(4, static_cast<int>(std::ceil(R / edge)));
    for (int i = 1; i <= n_bottom; ++i) profile.emplace_back(R - R * i / n_bottom, 0);
    // revolve_about_z wants the first point on top of the axis, the last at the bottom.
    const int segments = std::max(24, static_cast<int>(std::ceil(2 * M_PI * R / edge)));
    TriMesh m = revolve_about_z(profile, segments);
    m.V.col(0).array() += v[kOffset];
    m.V *= 1e-3;
    return m;
  }

  TriMesh resection(const std::vector<double>& v, const MakeOptions& options) const override {
    check(v);
    // The head above the neck cut: a cylinder about the head's axis a margin wider and taller
    // than the head, starting just above the cut (z = 0) so the implant overlaps the remaining
    // bone there and no faces coincide.
    const double R = v[kRadius] + kMarginMm, bottom = kBedOverlapMm, top = v[kHeight] + kMarginMm;
    const std::vector<Eigen::Vector2d> profile{{0, top}, {R, top}, {R, bottom}, {0, bottom}};
    const int segments = std::max(24, static_cast<int>(std::ceil(2 * M_PI * R / std::max(options.edge_m * 1e3, 0.5))));
    TriMesh m = revolve_about_z(profile, segments);
    m.V.col(0).array() += v[kOffset];
    m.V *= 1e-3;
    return m;
  }

  double articular_distance(const std::vector<double>& v, const Eigen::Vector3d& p_I) const override {
    const Eigen::Vector3d q = p_I * 1e3 - Eigen::Vector3d(v[kOffset], 0, 0);
    const double R = v[kRadius], H = v[kHeight], Rd = v[kDishRadius], rim = v[kDishFraction] * R;
    const double rho = std::hypot(q.x(), q.y());
    // The nearest of the dish (a spherical cap), the flat rim and the side.
    const Eigen::Vector3d centre(0, 0, H - depth(v) + Rd);
    // The dish is the part of its sphere below the centre within the rim: the sphere's nearest
    // point when that lies on the cap, else the rim circle.
    const Eigen::Vector3d radial = q - centre;
    const Eigen::Vector3d nearest = radial.norm() > 1e-12 ? Eigen::Vector3d(centre + Rd * radial.normalized()) : Eigen::Vector3d(centre - Eigen::Vector3d(0, 0, Rd));
    const bool on_cap = nearest.z() < centre.z() && std::hypot(nearest.x(), nearest.y()) <= rim;
    const double on_dish = on_cap ? std::abs(Rd - radial.norm()) : std::hypot(rho - rim, q.z() - H);
    const double on_rim = std::hypot(std::max({0.0, rim - rho, rho - R}), q.z() - H);
    const double on_side = std::hypot(rho - R, std::max({0.0, q.z() - H, -q.z()}));
    return std::min({on_dish, on_rim, on_side}) * 1e-3;
  }

 private:
  static constexpr double kMarginMm = 2.0;
  static constexpr double kBedOverlapMm = 0.3;
};

}  // namespace

const Family& radial_head_family() {
  static const RadialHead family;
  return family;
}

}  // namespace arthro::mesh::implant
