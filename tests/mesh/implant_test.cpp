#include "mesh/implant/family.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/metrics.h"
#include "mesh/thickness.h"

namespace arthro::mesh::implant {
namespace {

// A valid solid: closed, consistently outward, no self-intersections.
void expect_solid(const TriMesh& m, const std::string& what) {
  const MeshMetrics metrics = mesh_metrics(m);
  EXPECT_TRUE(metrics.topology.closed_manifold()) << what;
  EXPECT_EQ(metrics.topology.components, 1) << what;
  EXPECT_EQ(metrics.self_intersections, 0) << what;
  EXPECT_GT(metrics.volume_m3, 0) << what;
}

TEST(ImplantFamily, defaults_lie_within_their_bounds_and_names_carry_units) {
  for (const std::string& name : family_names()) {
    const Family& f = family(name);
    EXPECT_EQ(f.name(), name);
    for (const Parameter& p : f.parameters()) {
      EXPECT_LE(p.lower, p.value) << p.name;
      EXPECT_LE(p.value, p.upper) << p.name;
      EXPECT_LT(p.lower, p.upper) << p.name;
      if (p.unit != "1") EXPECT_EQ(p.name.substr(p.name.size() - p.unit.size()), p.unit) << p.name;
    }
    EXPECT_NO_THROW(f.check(default_values(f)));
  }
  EXPECT_THROW(family("hip_stem"), InputError);
}

TEST(ImplantFamily, every_corner_of_the_parameter_box_that_checks_is_a_valid_solid) {
  // Each parameter at its lower bound, default or upper bound, one at a time, then random
  // combinations: every set the family accepts must make a solid.
  for (const std::string& name : family_names()) {
    const Family& f = family(name);
    const auto params = f.parameters();
    std::vector<std::vector<double>> sets;
    for (std::size_t i = 0; i < params.size(); ++i)
      for (const double x : {params[i].lower, params[i].upper}) {
        auto v = default_values(f);
        v[i] = x;
        sets.push_back(v);
      }
    std::uint64_t state = 12345;
    for (int k = 0; k < 30; ++k) {
      auto v = default_values(f);
      for (std::size_t i = 0; i < params.size(); ++i) {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        const double u = static_cast<double>(state >> 11) / 9007199254740992.0;
        v[i] = params[i].lower + u * (params[i].upper - params[i].lower);
      }
      sets.push_back(v);
    }
    int made = 0;
    for (const auto& v : sets) {
      try {
        f.check(v);
      } catch (const InputError&) {
        continue;
      }
      MakeOptions coarse;
      coarse.edge_m = 1e-3;
      expect_solid(f.make(v, coarse), name + " " + parameter_text(f, v));
      ++made;
    }
    EXPECT_GT(made, static_cast<int>(params.size())) << name;
  }
}

TEST(ImplantFamily, parameters_that_cannot_make_a_solid_are_rejected_by_name) {
  const Family& dh = family("distal_humerus");
  const auto set = [&](const std::string& key, double x) {
    auto v = default_values(dh);
    v[static_cast<std::size_t>(parameter_index(dh, key))] = x;
    return v;
  };
  const auto message = [&](const std::vector<double>& v) {
    try {
      dh.check(v);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(set("trochlear_sulcus_radius_mm", 12.9)).find("ridges cross"), std::string::npos);
  auto thick = set("thickness_mm", 6);
  thick[static_cast<std::size_t>(parameter_index(dh, "trochlear_sulcus_radius_mm"))] = 6.5;
  EXPECT_NE(message(thick).find("inner surface would reach the axis"), std::string::npos) << message(thick);
  EXPECT_NE(message(set("capitellum_sagittal_radius_mm", 30)).find("outside its bounds"), std::string::npos);
  EXPECT_NE(message(set("capitellar_width_mm", std::nan(""))).find("capitellar_width_mm"), std::string::npos);
  auto v = set("capitellar_width_mm", 23);
  v[static_cast<std::size_t>(parameter_index(dh, "capitellum_transverse_radius_mm"))] = 10;
  EXPECT_NE(message(v).find("half of capitellar_width_mm"), std::string::npos);
  EXPECT_THROW(dh.make(set("trochlear_sulcus_radius_mm", 12.9)), InputError);
}

TEST(ImplantFamily, the_distal_humerus_has_the_radii_it_was_given) {
  const Family& dh = family("distal_humerus");
  const TriMesh m = dh.make(default_values(dh));
  // Farthest point from the flexion (x) axis is the medial ridge, 12.5 mm.
  double r_max = 0;
  for (Eigen::Index v = 0; v < m.num_vertices(); ++v) r_max = std::max(r_max, std::hypot(m.V(v, 1), m.V(v, 2)));
  EXPECT_NEAR(r_max, 12.5e-3, 1e-6);
  // The bed is `thickness` inside the smallest articular radius: the wall is at least that.
  EXPECT_GT(wall_thickness(m).min_m, 3e-3 - 1e-4);
}

TEST(ImplantFamily, the_axis_offset_and_tilt_move_the_component) {
  const Family& dh = family("distal_humerus");
  auto v = default_values(dh);
  const TriMesh base = dh.make(v);
  v[static_cast<std::size_t>(parameter_index(dh, "axis_offset_z_mm"))] = 2;
  const TriMesh moved = dh.make(v);
  EXPECT_NEAR((moved.V.col(2) - base.V.col(2)).mean(), 2e-3, 1e-12);
  v = default_values(dh);
  v[static_cast<std::size_t>(parameter_index(dh, "axis_varus_valgus_deg"))] = 5;
  const TriMesh tilted = dh.make(v);
  EXPECT_NEAR(mesh_metrics(tilted).volume_m3, mesh_metrics(base).volume_m3, 1e-12);
}

TEST(ImplantFamily, the_parameter_hash_is_stable_and_follows_every_value) {
  const Family& rh = family("radial_head");
  auto v = default_values(rh);
  const std::string h = parameter_hash(rh, v);
  EXPECT_EQ(h.size(), 64u);
  EXPECT_EQ(h, parameter_hash(rh, default_values(rh)));
  v[2] = std::nextafter(v[2], 100.0);
  EXPECT_NE(parameter_hash(rh, v), h);
}

TEST(ImplantFamily, make_is_deterministic) {
  const Family& dh = family("distal_humerus");
  const TriMesh a = dh.make(default_values(dh)), b = dh.make(default_values(dh));
  EXPECT_EQ(a.V, b.V);
  EXPECT_EQ(a.F, b.F);
}

}  // namespace
}  // namespace arthro::mesh::implant
