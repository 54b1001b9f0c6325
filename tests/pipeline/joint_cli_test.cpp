// arthro simulate and arthro analyze as a script uses them: a hinge joint written as files,
// the recording folder, the report's contract keys, and the exit codes for bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/csv.h"
#include "mesh/mesh_io.h"
#include "support/run_cli.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

namespace arthro {
namespace {

test::CliResult arthro(const std::string& args) { return test::run_arthro(ARTHRO_BINARY, args); }

// The ideal hinge of tests/sim/joint_test.cpp as a spec file.
// joint_extra goes into its `joint` map.
void write_hinge(const test::TempDir& dir, const std::string& extra = "", const std::string& joint_extra = "") {
  mesh::write_mesh(dir / "groove.stl", test::trough(0.0105, 0.025, 96, 11));
  mesh::write_mesh(dir / "spool.stl", test::cylinder(0.010, 0.020, 128, 9));
  test::write_text(dir / "hinge.yaml", R"(name: hinge
bones:
  - name: groove
    mesh: groove.stl
    fixed: true
    contact_faces: 0
    cartilage_mm: 0
    landmarks_mm: {medial_epicondyle: [0, 0, -20], lateral_epicondyle: [0, 0, 20], head_centre: [0, 300, 0]}
  - name: spool
    mesh: spool.stl
    mass_kg: 2
    contact_faces: 0
    cartilage_mm: 0.5
    landmarks_mm: {ulnar_styloid: [0, -250, 0], radial_styloid: [0, -250, 20]}
ligaments:                           # on the axis: they hold the spool in the groove's length
  - name: lateral
    origin: {bone: groove, point_mm: [0, 0, 30]}
    insertion: {bone: spool, point_mm: [0, 0, 20]}
    stiffness_N_per_mm: 10
    reference_strain: 0.01
  - name: medial
    origin: {bone: groove, point_mm: [0, 0, -30]}
    insertion: {bone: spool, point_mm: [0, 0, -20]}
    stiffness_N_per_mm: 10
    reference_strain: 0.01
muscles:
  - name: flexor
    origin: {bone: groove, point_mm: [15, 0, 0]}
    insertion: {bone: spool, point_mm: [0, -9, 0]}
    stiffness_N_per_mm: 0.1
    reference_strain: -0.5
joint: {proximal: groove, distal: spool, max_displacement_mm: 15)" + joint_extra + R"(}
protocols:
  settle: {duration_s: 0.2}
  flexion_passive: {max_flexion_deg: 60, min_flexion_deg: 0, hold_s: 0.1, servo_stiffness_Nm_per_deg: 0.01, servo_damping_Nms_per_deg: 0.0005, max_torque_Nm: 2}
  laxity: {loads_N: [1]}
)" + extra);
}

TEST(JointCli, simulate_then_analyze_writes_the_recording_report_and_plots) {
  test::TempDir dir;
  write_hinge(dir);
  const auto sim = arthro("simulate " + (dir / "hinge.yaml").string() + " --protocol laxity --out " + (dir / "rec").string() + " --json " +
                          (dir / "sim.json").string() + " -q");
  ASSERT_EQ(sim.code, 0) << sim.out;
  for (const char* f : {"recording.json", "unloaded.csv", "unloaded_contacts.csv", "valgus_1N.csv", "varus_1N.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir / "rec" / f)) << f;
  // Each run's closest approach to the dislocation guard: the spool turns about the groove's axis,
  // so the centre on it hardly moves.
  std::ifstream sim_in(dir / "sim.json");
  const nlohmann::json sj = nlohmann::json::parse(sim_in);
  ASSERT_EQ(sj["runs"].size(), 3u);
  for (const auto& run : sj["runs"]) {
    ASSERT_TRUE(run["max_displacement_mm"].is_number()) << run;
    EXPECT_GE(run["max_displacement_mm"].get<double>(), 0.0) << run;
    EXPECT_LT(run["max_displacement_mm"].get<double>(), 0.5) << run;
  }
  const auto ana = arthro("analyze " + (dir / "rec").string() + " --json " + (dir / "report.json").string());
  ASSERT_EQ(ana.code, 0) << ana.out;
  std::ifstream in(dir / "report.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  for (const char* key : {"rom_deg", "valgus_varus_range_deg", "cor_path_range_mm", "moment_arm_peak_cm", "laxity_deg", "cor", "angle_curves",
                          "carrying_angle_deg", "flexion_axis_translation_mm", "flexion_axis_rotation_deg", "internal_rotation_range_deg"})
    EXPECT_TRUE(r.contains(key)) << key;
  EXPECT_LT(std::abs(r["carrying_angle_deg"].get<double>()), 1.0);  // the spool's forearm hangs straight
  EXPECT_LT(r["flexion_axis_translation_mm"].get<double>(), 0.1);
  EXPECT_LT(r["internal_rotation_range_deg"].get<double>(), 0.5);  // the groove holds the spool's turn
  // The sweep turns back at 60 deg: laxity at 30 deg; at 90 deg null.
  EXPECT_TRUE(r["laxity_deg"]["load_1N"]["at_30_deg"].is_number());
  EXPECT_TRUE(r["laxity_deg"]["load_1N"]["varus_at_30_deg"].is_number());
  EXPECT_TRUE(r["laxity_deg"]["load_1N"]["at_90_deg"].is_null());
  EXPECT_GT(r["rom_deg"]["flexion"].get<double>(), 55.0);
  EXPECT_EQ(r["options"]["smoothing_s"], 0.05);  // a dynamic recording: the motion-capture filter
  EXPECT_LT(r["cor_path_range_mm"].get<double>(), 0.1);
  EXPECT_TRUE(r["laxity_deg"].contains("load_1N"));
  EXPECT_TRUE(r["moment_arm_peak_cm"].contains("flexor"));
  for (const auto& plot : r["plots"]) EXPECT_TRUE(std::filesystem::exists(plot.get<std::string>())) << plot;
  EXPECT_GE(r["plots"].size(), 5u);
  // The physiological elbow's table: the hinge is no elbow, and the table says where.
  std::map<std::string, nlohmann::json> targets;
  for (const auto& t : r["elbow_targets"]) targets[t["quantity"].get<std::string>()] = t;
  const nlohmann::json carrying = targets["carrying angle at extension"];
  EXPECT_EQ(carrying["value"], r["carrying_angle_deg"]);
  EXPECT_EQ(carrying["met"], false);  // 5–17 deg
  EXPECT_EQ(targets["COR path range (helical axes, sagittal)"]["met"], true);  // a hinge's axis does not move
  EXPECT_EQ(targets["passive ROM, flexion"]["met"], false);  // the sweep turns back at 60 deg
  EXPECT_TRUE(targets["laxity at 90° under 7 N"]["value"].is_null());  // loaded at 1 N only
  EXPECT_TRUE(targets["laxity at 90° under 7 N"]["met"].is_null());
  EXPECT_TRUE(targets["flexion axis translation"]["met"].is_null());  // published, no target
  EXPECT_NE(ana.out.find("physiological elbow targets met: "), std::string::npos) << ana.out;
}

TEST(JointCli, simulate_reports_how_near_each_run_came_to_the_dislocation_guard) {
  test::TempDir dir;
  // The guard's centre 10 mm off the hinge axis: the sweep to 60 deg carries it about 10 mm.
  write_hinge(dir, "", ", centre_mm: [0, 10, 0]");
  const auto sim = arthro("simulate " + (dir / "hinge.yaml").string() + " --out " + (dir / "rec").string() + " --json " + (dir / "sim.json").string() + " -q");
  ASSERT_EQ(sim.code, 0) << sim.out;
  std::ifstream in(dir / "sim.json");
  const nlohmann::json sj = nlohmann::json::parse(in);
  ASSERT_EQ(sj["runs"].size(), 1u);
  const double moved_mm = sj["runs"][0]["max_displacement_mm"].get<double>();
  EXPECT_GT(moved_mm, 8.0);
  EXPECT_LT(moved_mm, 12.0);
  // A guard just inside it stops the run, with nothing written.
  std::ostringstream guard;
  guard << " --set joint.max_displacement_mm=" << 0.99 * moved_mm;
  const auto tripped = arthro("simulate " + (dir / "hinge.yaml").string() + " --out " + (dir / "rec2").string() + guard.str() + " -q");
  EXPECT_EQ(tripped.code, 1) << tripped.out;
  EXPECT_NE(tripped.out.find("dislocated"), std::string::npos) << tripped.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "rec2"));
}

TEST(JointCli, equilibrium_model_is_one_flag_away_and_says_so_in_its_reports) {
  test::TempDir dir;
  write_hinge(dir);
  // The hinge's groove has no cartilage: the elastic foundation cannot take a layer of 0 mm.
  const auto none = arthro("simulate " + (dir / "hinge.yaml").string() + " --model equilibrium --out " + (dir / "none").string());
  EXPECT_EQ(none.code, 2) << none.out;
  EXPECT_NE(none.out.find("bones.spool / bones.groove"), std::string::npos) << none.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "none"));
  const auto sim = arthro("simulate " + (dir / "hinge.yaml").string() + " --model equilibrium --protocol flexion-passive --set bones.groove.cartilage_mm=0.25" +
                          " --set bones.spool.cartilage_mm=0.25 --out " + (dir / "rec").string() + " --json " + (dir / "sim.json").string() + " -q");
  ASSERT_EQ(sim.code, 0) << sim.out;
  std::ifstream sj(dir / "sim.json");
  EXPECT_EQ(nlohmann::json::parse(sj)["model"], "equilibrium");
  std::ifstream rj(dir / "rec" / "recording.json");
  const nlohmann::json rec = nlohmann::json::parse(rj);
  EXPECT_EQ(rec["model"], "equilibrium");
  EXPECT_TRUE(rec["runs"][0].contains("equilibrium"));
  const auto ana = arthro("analyze " + (dir / "rec").string() + " --no-plots --json " + (dir / "report.json").string());
  ASSERT_EQ(ana.code, 0) << ana.out;
  std::ifstream in(dir / "report.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  EXPECT_EQ(r["model"], "equilibrium");
  EXPECT_EQ(r["options"]["smoothing_s"], 0.0);  // exact poses are read raw
  EXPECT_LT(r["cor_path_range_mm"].get<double>(), 0.05);
  // An explicit window is taken as given.
  const auto smoothed = arthro("analyze " + (dir / "rec").string() + " --no-plots --smoothing-s 0.05 --json " + (dir / "smoothed.json").string());
  ASSERT_EQ(smoothed.code, 0) << smoothed.out;
  std::ifstream sm(dir / "smoothed.json");
  EXPECT_EQ(nlohmann::json::parse(sm)["options"]["smoothing_s"], 0.05);
  const auto bad = arthro("simulate " + (dir / "hinge.yaml").string() + " --model kinematic --out " + (dir / "bad").string());
  EXPECT_EQ(bad.code, 2);
}

TEST(JointCli, shaped_cartilage_leaves_its_clearance_reports_what_it_did_and_repeats) {
  // The spool's layer shaped to the groove: 10.5 - 10 - 0.25 (the groove's) - 0.1 (clearance)
  // = 0.15 mm where the groove turns under it, instead of the constant 0.25 mm.
  test::TempDir dir;
  write_hinge(dir);
  const std::string base = "simulate " + (dir / "hinge.yaml").string() +
                           " --model equilibrium --protocol flexion-passive --set bones.groove.cartilage_mm=0.25 --set bones.spool.cartilage_mm=0.25 -q";
  ASSERT_EQ(arthro(base + " --out " + (dir / "plain").string()).code, 0);
  std::string spec = test::read_bytes(dir / "hinge.yaml");
  const std::string at = "    cartilage_mm: 0.5\n";
  spec.replace(spec.find(at), at.size(), at + "    conforming_cartilage: {clearance_mm: 0.1, min_mm: 0.05, max_mm: 1.0, flexion_deg: [0, 60], axis: frame}\n");
  test::write_text(dir / "hinge.yaml", spec);
  for (const char* run : {"shaped", "again"}) {
    const auto r = arthro(base + " --out " + (dir / run).string());
    ASSERT_EQ(r.code, 0) << r.out;
  }
  std::ifstream in(dir / "shaped" / "recording.json");
  const nlohmann::json build = nlohmann::json::parse(in)["build"];
  ASSERT_TRUE(build["spool"].contains("conforming_cartilage")) << build;
  const nlohmann::json c = build["spool"]["conforming_cartilage"];
  EXPECT_GT(c["conforming_vertices"].get<int>(), 100) << c;
  EXPECT_NEAR(c["thickness_min_mm"].get<double>(), 0.15, 0.01) << c;
  EXPECT_EQ(c["bone_cut_vertices"], 0);
  // Its cartilage surface beside the recording, for the report's 3D view.
  ASSERT_EQ(build["spool"].value("surface_mesh", ""), "surface_spool.stl");
  const TriMesh surface = mesh::read_mesh(dir / "shaped" / "surface_spool.stl", LengthUnit::mm);
  EXPECT_GT(surface.num_faces(), 1000);
  EXPECT_FALSE(build["groove"].contains("surface_mesh"));
  // The same inputs, the same bytes.
  EXPECT_EQ(test::read_bytes(dir / "shaped" / "flexion.csv"), test::read_bytes(dir / "again" / "flexion.csv"));
  // The frame's axis given as the axis itself (through the joint centre, along the groove's Z):
  // the same shaping, the same motion, and the axis reported as the spec's.
  const std::string frame = "axis: frame}";
  spec.replace(spec.find(frame), frame.size(), "axis: {point_mm: [0, 0, 0], direction: [0, 0, 2]}}");
  test::write_text(dir / "hinge.yaml", spec);
  const auto given = arthro(base + " --out " + (dir / "given").string());
  ASSERT_EQ(given.code, 0) << given.out;
  EXPECT_EQ(test::read_bytes(dir / "shaped" / "flexion.csv"), test::read_bytes(dir / "given" / "flexion.csv"));
  std::ifstream given_in(dir / "given" / "recording.json");
  const nlohmann::json given_build = nlohmann::json::parse(given_in)["build"];
  EXPECT_EQ(given_build["cartilage_axis"]["source"], "spec") << given_build;
  EXPECT_NEAR(given_build["cartilage_axis"]["angle_from_frame_deg"].get<double>(), 0.0, 1e-9) << given_build;
  EXPECT_EQ(given_build["spool"]["conforming_cartilage"]["conforming_vertices"], c["conforming_vertices"]);
  // The two constant layers fill the groove (10 + 0.25 + 0.25 = 10.5 mm): the spool turns on its
  // axis. The shaped layer leaves the 0.1 mm clearance, and the spool moves in it as the muscle
  // and the ligaments pull.
  auto off_axis = [&](const char* run) {
    const CsvTable t = read_csv(dir / run / "flexion.csv");
    double most = 0;
    for (std::size_t r = 0; r < t.rows.size(); ++r) most = std::max(most, std::hypot(t.number(r, t.column("spool_x_m")), t.number(r, t.column("spool_y_m"))));
    return most;
  };
  EXPECT_LT(off_axis("plain"), 0.02e-3);
  EXPECT_GT(off_axis("shaped"), 0.03e-3);
  EXPECT_LT(off_axis("shaped"), 0.12e-3);
}

TEST(JointCli, bad_spec_and_bad_recording_exit_2_naming_the_place) {
  test::TempDir dir;
  write_hinge(dir, "stray_key: 1\n");
  auto r = arthro("simulate " + (dir / "hinge.yaml").string() + " --out " + (dir / "rec").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("hinge.yaml:line"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stray_key"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "rec"));
  write_hinge(dir);
  r = arthro("simulate " + (dir / "hinge.yaml").string() + " --protocol hop --out " + (dir / "rec").string());
  EXPECT_EQ(r.code, 2) << r.out;
  r = arthro("simulate " + (dir / "hinge.yaml").string() + " --out " + (dir / "rec").string() + " --set bones.spool.cartilage_mm=-1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("cartilage_mm"), std::string::npos) << r.out;
  r = arthro("analyze " + dir.path().string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("recording.json"), std::string::npos) << r.out;
  // A truncated frame file names its line.
  ASSERT_EQ(arthro("simulate " + (dir / "hinge.yaml").string() + " --protocol settle --out " + (dir / "rec").string() + " -q").code, 0);
  std::string csv = test::read_bytes(dir / "rec" / "settle.csv");
  test::write_text(dir / "rec" / "settle.csv", csv.substr(0, csv.size() / 2));
  r = arthro("analyze " + (dir / "rec").string() + " --no-plots");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("settle.csv:line"), std::string::npos) << r.out;
}

TEST(JointCli, a_dislocating_joint_exits_1_and_writes_no_recording) {
  test::TempDir dir;
  write_hinge(dir, "gravity_m_per_s2: [0, 9.81, 0]\n");
  const auto r = arthro("simulate " + (dir / "hinge.yaml").string() + " --protocol settle --out " + (dir / "rec").string() +
                        " --set joint.max_displacement_mm=3");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("dislocated"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "rec"));
}

}  // namespace
}  // namespace arthro
