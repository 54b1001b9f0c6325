// Reading joint specs: units converted once, every mistake named by file, line and key, and
// --set overrides applied to the YAML before it is checked.
#include "pipeline/joint_config.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/atomic_file.h"
#include "common/read_file.h"
#include "mesh/implant/family.h"
#include "sim/joint.h"
#include "support/temp_dir.h"

namespace arthro::pipeline {
namespace {

const char* kSpec = R"(name: test joint
side: left
bones:
  - name: humerus
    mesh: h.stl
    fixed: true
    cartilage_mm: 0.5
    landmarks_mm: {medial_epicondyle: [0, 0, -20], lateral_epicondyle: [0, 0, 20], head_centre: [0, 300, 0]}
  - name: ulna
    mesh: u.stl
    position_mm: [1, 2, 3]
    cartilage_mm: 0.75
    landmarks_mm: {ulnar_styloid: [0, -250, 0], radial_styloid: [0, -250, 20]}
ligaments:
  - name: band
    origin: {bone: humerus, point_mm: [0, 0, 20]}
    insertion: {bone: ulna, point_mm: [0, -20, 20]}
    stiffness_N_per_mm: 50
    reference_strain: 0.02
joint: {proximal: humerus, distal: ulna}
protocols:
  flexion_passive: {max_flexion_deg: 120, speed_deg_per_s: 60}
)";

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}, const std::string& name = "joint.yaml",
                     const std::filesystem::path& base = "/base") {
  try {
    load_joint_spec_text(text, name, base, sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(JointConfig, reads_units_once_into_si) {
  const sim::JointSpec s = load_joint_spec_text(kSpec, "joint.yaml", "/base");
  ASSERT_EQ(s.anatomy.bones.size(), 2u);
  EXPECT_EQ(s.anatomy.roles.side, sim::analysis::Side::left);
  EXPECT_EQ(s.anatomy.bones[0].mesh_file, std::filesystem::path("/base/h.stl"));
  EXPECT_DOUBLE_EQ(s.anatomy.bones[1].cartilage_m, 0.00075);
  EXPECT_TRUE(s.anatomy.bones[1].X_WB.translation().isApprox(Eigen::Vector3d(0.001, 0.002, 0.003)));
  EXPECT_TRUE(s.anatomy.bones[0].landmarks_B.at("head_centre").isApprox(Eigen::Vector3d(0, 0.3, 0)));
  ASSERT_EQ(s.anatomy.tissues.size(), 1u);
  EXPECT_DOUBLE_EQ(s.anatomy.tissues[0].stiffness_N_per_m, 50000.0);
  EXPECT_NEAR(s.passive.max_flexion_rad, 120 * M_PI / 180, 1e-12);
  EXPECT_NEAR(s.passive.speed_rad_per_s, 60 * M_PI / 180, 1e-12);
}

TEST(JointConfig, an_attachment_on_the_flexion_axis_is_read_and_checked) {
  EXPECT_FALSE(load_joint_spec_text(kSpec, "joint.yaml", "/base").anatomy.tissues[0].origin.on_axis);
  const sim::JointSpec s = load_joint_spec_text(replaced(kSpec, "point_mm: [0, 0, 20]}", "point_mm: [0, 0, 20], on_axis: true}"), "joint.yaml", "/base");
  EXPECT_TRUE(s.anatomy.tissues[0].origin.on_axis);
  EXPECT_FALSE(s.anatomy.tissues[0].insertion.on_axis);
  const std::string e = error_of(replaced(kSpec, "point_mm: [0, 0, 20]}", "point_mm: [0, 0, 20], on_axis: maybe}"));
  EXPECT_NE(e.find("on_axis"), std::string::npos) << e;
}

TEST(JointConfig, misspelt_key_names_file_line_and_the_nearest_key) {
  const std::string e = error_of(replaced(kSpec, "cartilage_mm: 0.75", "cartilage_mn: 0.75"));
  EXPECT_NE(e.find("joint.yaml:line 12"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'bones.cartilage_mm'"), std::string::npos) << e;
}

TEST(JointConfig, wrong_type_out_of_range_and_missing_keys_are_named) {
  std::string e = error_of(replaced(kSpec, "stiffness_N_per_mm: 50", "stiffness_N_per_mm: stiff"));
  EXPECT_NE(e.find("ligaments.stiffness_N_per_mm"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a number"), std::string::npos) << e;
  e = error_of(replaced(kSpec, "cartilage_mm: 0.5", "cartilage_mm: 50"));
  EXPECT_NE(e.find("outside [0, 20]"), std::string::npos) << e;
  e = error_of(replaced(kSpec, "    origin: {bone: humerus, point_mm: [0, 0, 20]}\n", ""));
  EXPECT_NE(e.find("missing key 'ligaments.origin'"), std::string::npos) << e;
  e = error_of(replaced(kSpec, "reference_strain: 0.02", "slack_length_mm: 20\n    reference_strain: 0.02"));
  EXPECT_NE(e.find("exactly one of slack_length_mm and reference_strain"), std::string::npos) << e;
  e = error_of(replaced(kSpec, "side: left", "side: both"));
  EXPECT_NE(e.find("expected right or left"), std::string::npos) << e;
  EXPECT_NE(error_of("bones: [").find("not valid YAML"), std::string::npos);
}

TEST(JointConfig, set_overrides_apply_by_dotted_key_and_item_name) {
  const sim::JointSpec s = load_joint_spec_text(kSpec, "joint.yaml", "/base", {"bones.ulna.cartilage_mm=1.5", "protocols.flexion_passive.speed_deg_per_s=30"});
  EXPECT_DOUBLE_EQ(s.anatomy.bones[1].cartilage_m, 0.0015);
  EXPECT_NEAR(s.passive.speed_rad_per_s, 30 * M_PI / 180, 1e-12);
  EXPECT_NE(error_of(kSpec, {"bones.femur.cartilage_mm=1"}).find("no item named 'femur'"), std::string::npos);
  EXPECT_NE(error_of(kSpec, {"bones.ulna.cartilage_mm=900"}).find("outside"), std::string::npos);
  EXPECT_NE(error_of(kSpec, {"noequals"}).find("expected key=value"), std::string::npos);
  // Found by fuzz_joint_spec: --set through a key whose value is a scalar threw a raw YAML
  // exception (a crash of the CLI) instead of naming the key.
  EXPECT_NE(error_of("name: x\nbones: just text\n", {"bones.humerus.contact_faces=1000"}).find("is not a mapping"), std::string::npos);
  EXPECT_NE(error_of("just text", {"a.b=1"}).find("a joint spec is a mapping"), std::string::npos);
}

TEST(JointConfig, a_tissue_on_an_unknown_bone_is_named_when_the_joint_is_built) {
  test::TempDir dir;
  const sim::JointSpec spec = load_joint_spec_text(replaced(kSpec, "insertion: {bone: ulna", "insertion: {bone: ulnaa"), "joint.yaml", dir.path());
  Progress progress;
  try {
    sim::build_joint(spec, progress);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    // The meshes are missing too; whichever comes first names what to fix.
    const std::string m = e.what();
    EXPECT_TRUE(m.find("h.stl") != std::string::npos || m.find("ulnaa") != std::string::npos) << m;
  }
}

TEST(JointConfig, conforming_cartilage_is_read_into_si_and_checked) {
  const std::string shaped = replaced(kSpec, "    cartilage_mm: 0.75\n",
                                      "    cartilage_mm: 0.75\n    conforming_cartilage: {clearance_mm: 0.3, min_mm: 0.5, max_mm: 2.5, flexion_deg: [10, 130], step_deg: 2, "
                                      "congruence_mm: 1.5, axis: frame, cut_bone: true, fill_bone_mm: 1.5}\n");
  const sim::ConformingCartilage c = load_joint_spec_text(shaped, "joint.yaml", "/base").anatomy.bones[1].conforming;
  EXPECT_TRUE(c.enabled);
  EXPECT_DOUBLE_EQ(c.clearance_m, 0.0003);
  EXPECT_DOUBLE_EQ(c.min_m, 0.0005);
  EXPECT_DOUBLE_EQ(c.max_m, 0.0025);
  EXPECT_NEAR(c.flexion_lo_rad, 10 * M_PI / 180, 1e-12);
  EXPECT_NEAR(c.flexion_hi_rad, 130 * M_PI / 180, 1e-12);
  EXPECT_NEAR(c.step_rad, 2 * M_PI / 180, 1e-12);
  EXPECT_DOUBLE_EQ(c.congruence_m, 0.0015);
  EXPECT_EQ(c.axis, sim::ConformingCartilage::Axis::frame);
  EXPECT_TRUE(c.cut_bone);
  EXPECT_DOUBLE_EQ(c.fill_bone_m, 0.0015);
  EXPECT_DOUBLE_EQ(sim::ConformingCartilage{}.fill_bone_m, 0.0);
  // An axis the spec gives, in the proximal bone's frame: millimetres, its direction normalised.
  const sim::ConformingCartilage given =
      load_joint_spec_text(replaced(shaped, "axis: frame", "axis: {point_mm: [4.5, -289, -12.3], direction: [0, 0, 2]}"), "joint.yaml", "/base").anatomy.bones[1].conforming;
  EXPECT_EQ(given.axis, sim::ConformingCartilage::Axis::given);
  EXPECT_TRUE(given.axis_P.point.isApprox(Eigen::Vector3d(0.0045, -0.289, -0.0123)));
  EXPECT_TRUE(given.axis_P.direction.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_NE(error_of(replaced(shaped, "axis: frame", "axis: {point_mm: [0, 0, 0], direction: [0, 0, 0]}")).find("conforming_cartilage.axis.direction': must not be zero"), std::string::npos)
      << error_of(replaced(shaped, "axis: frame", "axis: {point_mm: [0, 0, 0], direction: [0, 0, 0]}"));
  EXPECT_NE(error_of(replaced(shaped, "axis: frame", "axis: {direction: [0, 0, 1]}")).find("point_mm"), std::string::npos);
  EXPECT_NE(error_of(replaced(shaped, "fill_bone_mm: 1.5", "fill_bone_mm: -1")).find("fill_bone_mm"), std::string::npos);
  EXPECT_FALSE(load_joint_spec_text(kSpec, "joint.yaml", "/base").anatomy.bones[1].conforming.enabled);
  EXPECT_NE(error_of(replaced(shaped, "max_mm: 2.5", "max_mm: 0.2")).find("must be at least min_mm"), std::string::npos);
  EXPECT_NE(error_of(replaced(shaped, "flexion_deg: [10, 130]", "flexion_deg: [130, 10]")).find("conforming_cartilage.flexion_deg"), std::string::npos);
  EXPECT_NE(error_of(replaced(shaped, "axis: frame", "axis: best")).find("expected fit, frame or {point_mm, direction}, got 'best'"), std::string::npos);
  EXPECT_NE(error_of(replaced(shaped, "step_deg: 2", "stpe_deg: 2")).find("did you mean 'bones.conforming_cartilage.step_deg'"), std::string::npos);
  const std::string on_fixed = replaced(kSpec, "    cartilage_mm: 0.5\n", "    cartilage_mm: 0.5\n    conforming_cartilage: {}\n");
  EXPECT_NE(error_of(on_fixed).find("only a moving bone's cartilage is shaped"), std::string::npos) << error_of(on_fixed);
}

TEST(JointConfig, an_articular_surface_reads_its_fitted_parameters) {
  test::TempDir dir;
  write_file_atomic((dir.path() / "fit.yaml").string(), "family: distal_humerus\nparameters:\n  thickness_mm: 2.5\n");
  const std::string spec = replaced(kSpec, "    cartilage_mm: 0.5\n", "    cartilage_mm: 0.5\n    articular_surface: {parameters: fit.yaml, edge_mm: 0.8}\n");
  const sim::ArticularSurface a = load_joint_spec_text(spec, "joint.yaml", dir.path()).anatomy.bones[0].articular_surface;
  EXPECT_EQ(a.family, "distal_humerus");
  EXPECT_EQ(a.file, dir.path() / "fit.yaml");
  EXPECT_DOUBLE_EQ(a.edge_m, 0.0008);
  const auto& family = mesh::implant::family("distal_humerus");
  ASSERT_EQ(a.values.size(), family.parameters().size());
  EXPECT_DOUBLE_EQ(a.values[static_cast<std::size_t>(mesh::implant::parameter_index(family, "thickness_mm"))], 2.5);
  std::string e;
  try {
    load_joint_spec_text(replaced(spec, "fit.yaml", "missing.yaml"), "joint.yaml", dir.path());
  } catch (const InputError& err) {
    e = err.what();
  }
  EXPECT_NE(e.find("missing.yaml"), std::string::npos) << e;
  const std::string on_moving = replaced(kSpec, "    cartilage_mm: 0.75\n", "    cartilage_mm: 0.75\n    articular_surface: {parameters: fit.yaml}\n");
  EXPECT_NE(error_of(on_moving).find("only a fixed bone's articular surface"), std::string::npos) << error_of(on_moving);
}

}  // namespace
}  // namespace arthro::pipeline

// The models' settings in the sample's spec.
namespace arthro::sim {
namespace {

// What loading `text` as the sample's spec refuses ("" when it loads).
std::string sample_error(const std::string& text) {
  const std::filesystem::path file = test::source_path("samples/elbow/joint.yaml");
  return pipeline::error_of(text, {}, file.string(), file.parent_path());
}

TEST(EquilibriumSpec, wrap_settings_are_read_and_checked) {
  const std::filesystem::path file = test::source_path("samples/elbow/joint.yaml");
  const std::string text = read_file(file, "joint spec") +
                           "\nequilibrium:\n  wrap: true\n  wrap_regularisation_N_per_m: 0.5\n  wrap_spacing_N_per_m: 50\n  node_contact_stiffness_N_per_m: 2e5\n";
  const JointSpec spec = pipeline::load_joint_spec_text(text, file.string(), file.parent_path(), {});
  EXPECT_TRUE(spec.equilibrium.wrap);
  EXPECT_DOUBLE_EQ(spec.equilibrium.wrap_regularisation_N_per_m, 0.5);
  EXPECT_DOUBLE_EQ(spec.equilibrium.wrap_spacing_N_per_m, 50);
  EXPECT_DOUBLE_EQ(spec.equilibrium.node_contact_stiffness_N_per_m, 2e5);
  EXPECT_FALSE(pipeline::load_joint_spec(file).equilibrium.wrap);
  for (const char* bad : {"\nequilibrium:\n  wrap: maybe\n", "\nequilibrium:\n  wrap_spacing_N_per_m: -1\n", "\nequilibrium:\n  node_contact_stiffness_N_per_m: 0\n"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(pipeline::load_joint_spec_text(read_file(file, "joint spec") + bad, file.string(), file.parent_path(), {}), InputError);
  }
}

TEST(EquilibriumSpec, a_tissues_own_wrap_is_read_and_checked) {
  const std::filesystem::path file = test::source_path("samples/elbow/joint.yaml");
  const std::string text = read_file(file, "joint spec");
  const std::string at = "  - name: triceps\n";
  ASSERT_NE(text.find(at), std::string::npos);
  auto with = [&](const std::string& line) {
    std::string t = text;
    t.insert(t.find(at) + at.size(), line);
    return t;
  };
  const JointSpec spec = pipeline::load_joint_spec_text(with("    wrap: true\n"), file.string(), file.parent_path(), {});
  for (const TissueSpec& t : spec.anatomy.tissues)
    if (t.name == "triceps") EXPECT_EQ(t.wrap, std::optional<bool>(true));
    else EXPECT_FALSE(t.wrap.has_value()) << t.name;
  const std::string e = sample_error(with("    wrap: often\n"));
  EXPECT_NE(e.find("wrap"), std::string::npos) << e;
  EXPECT_NE(e.find("often"), std::string::npos) << e;
}

TEST(EquilibriumSpec, model_and_settings_are_read_and_checked) {
  const std::filesystem::path file = test::source_path("samples/elbow/joint.yaml");
  const std::string text = read_file(file, "joint spec") + "\nmodel: equilibrium\nequilibrium:\n  contact_law: nonlinear\n  field_spacing_mm: 0.4\n";
  const JointSpec spec = pipeline::load_joint_spec_text(text, file.string(), file.parent_path(), {});
  EXPECT_EQ(spec.model, JointModel::equilibrium);
  EXPECT_EQ(spec.equilibrium.contact_law, ContactLawKind::nonlinear);
  EXPECT_NEAR(spec.equilibrium.field_spacing_m, 0.4e-3, 1e-12);
  EXPECT_EQ(pipeline::load_joint_spec(file).model, JointModel::dynamic);
  for (const char* bad : {"\nmodel: kinematic\n", "\nequilibrium:\n  contact_law: hertz\n", "\nequilibrium:\n  field_spacing_mm: 0\n"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(pipeline::load_joint_spec_text(read_file(file, "joint spec") + bad, file.string(), file.parent_path(), {}), InputError);
  }
}

TEST(DynamicSpec, contact_settings_are_read_and_checked) {
  const std::filesystem::path file = test::source_path("samples/elbow/joint.yaml");
  std::string text = read_file(file, "joint spec");
  const std::string at = "  iterations: 50\n";
  ASSERT_NE(text.find(at), std::string::npos);
  auto with = [&](const std::string& lines) {
    std::string t = text;
    t.replace(t.find(at), at.size(), at + lines);
    return t;
  };
  EXPECT_EQ(pipeline::load_joint_spec(file).dynamic.contact, DynamicContact::shell);
  EXPECT_EQ(pipeline::load_joint_spec(file).dynamic.chains, DynamicChains::segments);
  const JointSpec spec =
      pipeline::load_joint_spec_text(with("  contact: elastic_foundation\n  contact_damping_s: 0.002\n  chains: whole_length\n"), file.string(), file.parent_path(), {});
  EXPECT_EQ(spec.dynamic.contact, DynamicContact::elastic_foundation);
  EXPECT_DOUBLE_EQ(spec.dynamic.contact_damping_s, 0.002);
  EXPECT_EQ(spec.dynamic.chains, DynamicChains::whole_length);
  for (const char* bad : {"  contact: hertz\n", "  contact_damping_s: -1\n", "  chains: beads\n"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(pipeline::load_joint_spec_text(with(bad), file.string(), file.parent_path(), {}), InputError);
  }
  const std::string e = sample_error(with("  chains: beads\n"));
  EXPECT_NE(e.find("chains"), std::string::npos) << e;
  EXPECT_NE(e.find("beads"), std::string::npos) << e;
}

}  // namespace
}  // namespace arthro::sim
