#include "export/printability.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "support/shapes.h"

namespace arthro::exporter {
namespace {

TEST(ProcessProfile, the_built_in_profiles_are_consistent_and_unknown_names_list_them) {
  ASSERT_EQ(process_profiles().size(), 3u);
  for (const auto& p : process_profiles()) EXPECT_NO_THROW(check_profile(p, p.name));
  EXPECT_DOUBLE_EQ(process_profile("ebm_ti6al4v").layer_m, 0.05e-3);
  try {
    process_profile("sls_nylon");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ebm_ti6al4v, sla_resin, fdm_pla"), std::string::npos) << e.what();
  }
  ProcessProfile p = process_profile("fdm_pla");
  p.min_feature_m = 2 * p.min_wall_m;
  EXPECT_THROW(check_profile(p, "x"), InputError);
}

TEST(PrintCheck, a_box_is_a_printable_solid) {
  const PrintCheck c = check_printable(test::box({0, 0, 0}, {0.01, 0.01, 0.01}), &process_profile("ebm_ti6al4v"));
  EXPECT_TRUE(c.printable()) << c.problems();
  EXPECT_NEAR(c.min_thickness_m, 0.01, 1e-12);
  EXPECT_NEAR(c.volume_m3, 1e-6, 1e-15);
}

TEST(PrintCheck, a_thin_wall_is_reported_where_it_is) {
  const TriMesh plate = test::box({0, 0, 0.003}, {0.02, 0.02, 0.0037});  // 0.7 mm
  const PrintCheck ebm = check_printable(plate, &process_profile("ebm_ti6al4v"));
  EXPECT_TRUE(ebm.solid());
  ASSERT_EQ(ebm.violations.size(), 2u);
  EXPECT_EQ(ebm.violations[0].kind, "wall");
  EXPECT_NEAR(ebm.violations[0].value_m, 0.0007, 1e-9);
  EXPECT_NEAR(ebm.violations[0].limit_m, 0.0008, 1e-12);
  EXPECT_GE(ebm.violations[0].p_m.z(), 0.003 - 1e-12);
  EXPECT_LE(ebm.violations[0].p_m.z(), 0.0037 + 1e-12);
  EXPECT_TRUE(check_printable(plate, &process_profile("sla_resin")).printable());
}

TEST(PrintCheck, thinner_than_a_feature_or_two_layers_is_its_own_kind) {
  const PrintCheck c = check_printable(test::box({0, 0, 0}, {0.02, 0.02, 0.00008}), &process_profile("ebm_ti6al4v"));
  bool feature = false, layer = false;
  for (const auto& v : c.violations) {
    feature = feature || v.kind == "feature";
    layer = layer || v.kind == "layer";
  }
  EXPECT_TRUE(feature);
  EXPECT_TRUE(layer);
}

TEST(PrintCheck, open_and_flat_meshes_are_not_solids) {
  TriMesh open = test::box({0, 0, 0}, {0.01, 0.01, 0.01});
  open.F.conservativeResize(open.num_faces() - 1, 3);
  const PrintCheck c = check_printable(open);
  EXPECT_FALSE(c.solid());
  EXPECT_NE(c.problems().find("open (boundary) edges"), std::string::npos);
  EXPECT_FALSE(check_printable(TriMesh{}).solid());
}

}  // namespace
}  // namespace arthro::exporter
