#include "optimize/fit.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/implant/install.h"

namespace arthro::optimize {
namespace {

using mesh::implant::Placement;

// A right-arm placement (mirrored), as the sample humerus has it.
Placement right_arm() {
  return mesh::implant::placement_from_axes({0.0045, -0.289, -0.0123}, {0.03, 0.0, 1.0}, {0.0, 1.0, 0.02}, {1.0, 0.0, -0.03});
}

// Vertices of the member's articular surface (outer surface, not bed or end faces), bone frame.
std::vector<Eigen::Vector3d> articular_samples(const mesh::implant::Family& f, const std::vector<double>& v, const Placement& p) {
  const TriMesh m = f.make(v, {0.6e-3});
  std::vector<Eigen::Vector3d> out;
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    const Eigen::Vector3d q = m.V.row(i).transpose();
    if (f.articular_distance(v, q) < 1e-6) out.push_back(p.to_bone(q));
  }
  return out;
}

TEST(Fit, recovers_a_sampled_distal_humerus_member_from_the_defaults) {
  const auto& f = mesh::implant::family("distal_humerus");
  std::vector<double> truth = mesh::implant::default_values(f);
  const std::vector<std::pair<std::string, double>> changes{{"capitellum_sagittal_radius_mm", 12.3}, {"trochlear_sulcus_radius_mm", 9.6},
                                                            {"medial_ridge_radius_mm", 13.1},      {"lateral_ridge_radius_mm", 11.2},
                                                            {"axis_offset_y_mm", 1.2},             {"axis_offset_z_mm", -0.7},
                                                            {"axis_varus_valgus_deg", 2.5}};
  for (const auto& [n, v] : changes) truth[static_cast<std::size_t>(mesh::implant::parameter_index(f, n))] = v;
  const Placement p = right_arm();
  const std::vector<Eigen::Vector3d> points = articular_samples(f, truth, p);
  ASSERT_GT(points.size(), 1000u);
  FitSettings s;
  s.free = {"capitellum_sagittal_radius_mm", "trochlear_sulcus_radius_mm", "medial_ridge_radius_mm", "lateral_ridge_radius_mm",
            "axis_offset_x_mm", "axis_offset_y_mm", "axis_offset_z_mm", "axis_varus_valgus_deg", "axis_internal_external_deg"};
  const FitResult r = fit_family(f, points, p, mesh::implant::default_values(f), s);
  EXPECT_LT(r.rms_m, 0.02e-3);
  for (const std::string& n : s.free) {
    const auto i = static_cast<std::size_t>(mesh::implant::parameter_index(f, n));
    EXPECT_NEAR(r.values[i], truth[i], n.find("_deg") != std::string::npos ? 0.2 : 0.05) << n;
  }
}

TEST(Fit, unknown_parameter_and_too_few_points_are_refused) {
  const auto& f = mesh::implant::family("distal_humerus");
  FitSettings s;
  s.free = {"capitelum_radius_mm"};
  std::vector<Eigen::Vector3d> points(100, Eigen::Vector3d::Zero());
  EXPECT_THROW(fit_family(f, points, right_arm(), mesh::implant::default_values(f), s), InputError);
  EXPECT_THROW(fit_family(f, {Eigen::Vector3d::Zero()}, right_arm(), mesh::implant::default_values(f)), InputError);
}

TEST(Fit, radial_head_distance_is_zero_on_its_articular_surface) {
  const auto& f = mesh::implant::family("radial_head");
  const std::vector<double> v = mesh::implant::default_values(f);
  const TriMesh m = f.make(v, {0.5e-3});
  int on = 0;
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) on += f.articular_distance(v, m.V.row(i).transpose()) < 1e-9;
  EXPECT_GT(on, m.num_vertices() / 3);
  // Above the dish's lowest point (depth 3.62 mm below the 10 mm rim): straight down to it.
  const double bottom = 0.010 - (0.0125 - std::sqrt(0.0125 * 0.0125 - 0.0088 * 0.0088));
  EXPECT_NEAR(f.articular_distance(v, Eigen::Vector3d(0, 0, bottom + 0.001)), 0.001, 1e-9);
  EXPECT_NEAR(f.articular_distance(v, Eigen::Vector3d(0, 0, 0.05)), std::hypot(0.05 - 0.010, 0.0088), 1e-9);
}

}  // namespace
}  // namespace arthro::optimize
