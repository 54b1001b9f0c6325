// The arthro executable as a script would use it: exit codes, messages, and outputs.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/cli_test.h"

namespace arthro::test {
namespace {

TEST(Cli, version_and_help) {
  const Result v = arthro("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.out.find("arthro 0."), std::string::npos);
  for (const char* sub : {"reconstruct", "scan-sim", "metrics", "validate", "simulate", "analyze", "laxity", "camera-calibrate", "goniometer-fit", "config defaults",
                          "repair", "implant defaults", "implant make", "export batch", "implant fit", "optimize", "optimize recover", "sensitivity",
                          "sensitivity merge", "run", "sweep", "sweep merge", "sweep slurm"}) {
    const Result h = arthro(std::string(sub) + " --help");
    EXPECT_EQ(h.code, 0) << sub;
    EXPECT_NE(h.out.find("Usage"), std::string::npos) << sub;
  }
}

TEST(Cli, usage_errors_exit_2) {
  EXPECT_EQ(arthro("reconstruct").code, 2);  // missing SCAN and --out
  EXPECT_EQ(arthro("no-such-command").code, 2);
  EXPECT_EQ(arthro("reconstruct a.xyz --out b.stl --units furlong").code, 2);
}

TEST(Cli, bad_input_exits_2_names_the_file_and_writes_nothing) {
  TempDir dir;
  write_text(dir / "bad.xyz", "1 2 3\n4 inf 6\n");
  const Result r = arthro("reconstruct " + (dir / "bad.xyz").string() + " --out " + (dir / "out.stl").string() + " --json " + (dir / "r.json").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("bad.xyz:line 2"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.stl"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r.json"));
  EXPECT_EQ(dir.entries(), 1);

  write_text(dir / "few.xyz", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
  const Result few = arthro("reconstruct " + (dir / "few.xyz").string() + " --out " + (dir / "out.stl").string());
  EXPECT_EQ(few.code, 2);
  EXPECT_NE(few.out.find("4 points"), std::string::npos) << few.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.stl"));

  write_text(dir / "c.yaml", "decimate:\n  traget_faces: 10\n");
  const Result cfg = arthro("reconstruct " + (dir / "few.xyz").string() + " --out " + (dir / "out.stl").string() + " --config " + (dir / "c.yaml").string());
  EXPECT_EQ(cfg.code, 2);
  EXPECT_NE(cfg.out.find("did you mean 'decimate.target_faces'"), std::string::npos) << cfg.out;
}

TEST(Cli, a_stage_that_cannot_succeed_exits_1_and_writes_nothing) {
  TempDir dir;
  // An open surface (a hemisphere patch) with hole filling off cannot become a closed solid.
  std::string text;
  for (int i = 1; i <= 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const double th = 1.2 * i / 40.0, ph = 6.2831853 * j / 40.0;
      text += std::to_string(10 * std::sin(th) * std::cos(ph)) + " " + std::to_string(10 * std::sin(th) * std::sin(ph)) + " " + std::to_string(10 * std::cos(th)) + "\n";
    }
  write_text(dir / "cap.xyz", text);
  write_text(dir / "c.yaml", "reconstruct:\n  method: advancing_front\nrepair:\n  fill_holes: false\n");
  const Result r = arthro("reconstruct " + (dir / "cap.xyz").string() + " --out " + (dir / "out.stl").string() + " --target-faces 2000 --config " + (dir / "c.yaml").string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("not closed"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.stl"));
}

TEST(Cli, scan_sim_reconstruct_metrics_round_trip_with_json_report) {
  TempDir dir;
  const std::string truth = source_path("samples/elbow/truth/radius_truth.stl").string();
  ASSERT_EQ(arthro("scan-sim " + truth + " --out " + (dir / "s.xyz").string() + " --points 8000 --seed 4 -q").code, 0);
  ASSERT_EQ(arthro("scan-sim " + truth + " --out " + (dir / "s2.xyz").string() + " --points 8000 --seed 4 -q").code, 0);
  EXPECT_EQ(read_bytes(dir / "s.xyz"), read_bytes(dir / "s2.xyz"));

  const Result rec = arthro("reconstruct " + (dir / "s.xyz").string() + " --out " + (dir / "r.stl").string() + " --target-faces 3000 --json " + (dir / "r.json").string());
  ASSERT_EQ(rec.code, 0) << rec.out;
  const auto report = nlohmann::json::parse(read_bytes(dir / "r.json"));
  EXPECT_EQ(report["faces"], 3000);
  EXPECT_EQ(report["closed_manifold"], true);
  EXPECT_EQ(report["self_intersections"], 0);
  for (const char* key : {"vertices", "volume_mm3", "distance_to_reference_mm", "timings_s", "peak_memory_mb", "fixes", "cleanup", "config"})
    EXPECT_TRUE(report.contains(key)) << key;
  EXPECT_LT(report["distance_to_reference_mm"]["mean"].get<double>(), 0.1);

  const Result met = arthro("metrics " + (dir / "r.stl").string() + " --reference " + truth + " --samples 20000 --json -");
  ASSERT_EQ(met.code, 0) << met.out;
  const auto m = nlohmann::json::parse(met.out.substr(met.out.find('{')));
  EXPECT_LT(m["distance_to_reference_mm"]["p99"].get<double>(), 0.3);
  EXPECT_EQ(m["closed_manifold"], true);
}

// Determinism as users see it: runs of the same command give the same bytes, whatever the heap
// layout. CGAL's surface mesher orders its output by handle address, which follows what the
// allocator handed out before; the reconstruction puts it in canonical order. MALLOC_TOP_PAD_
// moves the heap as a different binary or earlier allocations would (it made the bytes differ
// before the canonical order).
TEST(Cli, reconstruct_gives_identical_bytes_whatever_the_heap_layout) {
  TempDir dir;
  const std::string truth = source_path("samples/elbow/truth/ulna_truth.stl").string();
  ASSERT_EQ(arthro("scan-sim " + truth + " --out " + (dir / "s.xyz").string() + " --points 6000 --seed 9 -q").code, 0);
  const std::string args = " reconstruct " + (dir / "s.xyz").string() + " --target-faces 2000 -q --out ";
  ASSERT_EQ(arthro(args + (dir / "a.stl").string()).code, 0);
  ASSERT_EQ(run_arthro("MALLOC_TOP_PAD_=1000000 " ARTHRO_BINARY, args + (dir / "b.stl").string()).code, 0);
  ASSERT_EQ(run_arthro("MALLOC_TOP_PAD_=3000000 " ARTHRO_BINARY, args + (dir / "c.stl").string()).code, 0);
  const std::string a = read_bytes(dir / "a.stl");
  EXPECT_EQ(a.size(), 84u + 50u * 2000u);
  EXPECT_EQ(a, read_bytes(dir / "b.stl"));
  EXPECT_EQ(a, read_bytes(dir / "c.stl"));
}

// --max-input-mb: an input (or a decompressed block of one) over the bound is refused before
// it is read or allocated, naming the file, with exit 2 and no output.
TEST(Cli, inputs_over_the_configured_memory_bound_are_refused_before_allocating) {
  TempDir dir;
  const std::string scan = source_path("samples/elbow/scans/humerus_scan.xyz").string();  // about 2 MB
  Result r = arthro("--max-input-mb 1 reconstruct " + scan + " --out " + (dir / "h.stl").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("humerus_scan.xyz"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("over the input limit of 1048576 bytes"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "h.stl"));

  // A 100 kB compressed PCD whose block announces 1.2 MB (within LZF's ratio, and as many
  // points as the file has bytes: it passes the readers' own plausibility checks).
  const int n = 100000;
  std::string pcd = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
                    std::to_string(n) + "\nDATA binary_compressed\n";
  const std::uint32_t compressed = 100000, uncompressed = 12u * n;
  pcd.append(reinterpret_cast<const char*>(&compressed), 4);
  pcd.append(reinterpret_cast<const char*>(&uncompressed), 4);
  pcd.append(compressed, '\x1f');
  write_text(dir / "big.pcd", pcd);
  r = arthro("--max-input-mb 1 reconstruct " + (dir / "big.pcd").string() + " --out " + (dir / "p.stl").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("big.pcd"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("decompressed PCD data is 1200000 bytes, over the input limit"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "p.stl"));
  EXPECT_EQ(arthro("--max-input-mb 0 --version").code, 2);
}

TEST(Cli, a_bone_mesh_in_metres_read_as_millimetres_draws_a_warning) {
  const Result r = arthro("metrics " + source_path("samples/elbow/bones/arm_r_ulna.vtp").string());
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("warning"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--units m"), std::string::npos) << r.out;
  EXPECT_EQ(arthro("metrics " + source_path("samples/elbow/bones/arm_r_ulna.vtp").string() + " --units m").out.find("warning"), std::string::npos);
}

TEST(Cli, config_defaults_prints_every_section) {
  const Result r = arthro("config defaults");
  EXPECT_EQ(r.code, 0);
  for (const char* key : {"cleanup:", "reconstruct:", "repair:", "smooth:", "remesh:", "decimate:", "target_faces: 7000", "grid_cell_mm"})
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
}


TEST(Cli, validate_writes_the_contract_report_and_svg_plots) {
  TempDir dir;
  const Result r = arthro("validate --scene incline --json " + (dir / "v.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("acceleration_m_per_s2"), std::string::npos) << r.out;
  const auto report = nlohmann::json::parse(read_bytes(dir / "v.json"));
  EXPECT_TRUE(report["all_pass"].get<bool>());
  ASSERT_EQ(report["scenes"].size(), 1u);
  EXPECT_EQ(report["scenes"][0]["name"], "incline");
  for (const auto& m : report["scenes"][0]["metrics"])
    for (const char* key : {"name", "value", "expected", "error_rel", "pass"}) EXPECT_TRUE(m.contains(key)) << key;
  const std::string svg = read_bytes(dir / "v.incline.travel.svg");
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("friction=0.3"), std::string::npos);
}

TEST(Cli, validate_twice_gives_identical_metrics_and_plots) {
  TempDir dir;
  ASSERT_EQ(arthro("validate --scene wrap-sphere --set segments=10 --json " + (dir / "a.json").string()).code, 0);
  ASSERT_EQ(arthro("validate --scene wrap-sphere --set segments=10 --json " + (dir / "b.json").string()).code, 0);
  const auto a = nlohmann::json::parse(read_bytes(dir / "a.json")), b = nlohmann::json::parse(read_bytes(dir / "b.json"));
  EXPECT_EQ(a["scenes"][0]["metrics"].dump(), b["scenes"][0]["metrics"].dump());
  EXPECT_EQ(a["scenes"][0]["steps"], b["scenes"][0]["steps"]);
  EXPECT_EQ(read_bytes(dir / "a.wrap-sphere.length.svg"), read_bytes(dir / "b.wrap-sphere.length.svg"));
}

TEST(Cli, validate_failure_exits_1_and_bad_keys_exit_2) {
  // Without split impulse an elastic ball gains energy: the scene fails, the report says so.
  const Result fail = arthro("validate --scene restitution --set restitution=1 --set split_impulse=0 --json -");
  EXPECT_EQ(fail.code, 1);
  EXPECT_NE(fail.out.find("\"all_pass\": false"), std::string::npos) << fail.out;
  const Result unknown = arthro("validate --scene mass-spring --set mass=3");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.out.find("--set mass"), std::string::npos) << unknown.out;
  EXPECT_EQ(arthro("validate --scene pendulum").code, 2);
  EXPECT_EQ(arthro("validate --scene restitution --set restitution=1.5").code, 2);
  EXPECT_EQ(arthro("validate --set time_step_s=nan").code, 2);
  EXPECT_EQ(arthro("validate --set no_such_key=1").code, 2);
  TempDir dir;
  EXPECT_EQ(arthro("validate --scene incline --json " + (dir / "missing" / "v.json").string()).code, 2);
  EXPECT_EQ(dir.entries(), 0);
  const Result keys = arthro("validate --scene wrap-cylinder --keys");
  EXPECT_EQ(keys.code, 0);
  EXPECT_NE(keys.out.find("segment_stiffness_N_per_m"), std::string::npos);
}


TEST(Cli, goniometer_fit_reports_the_line_and_converts_a_voltage_log) {
  TempDir dir;
  write_text(dir / "cal.csv", "angle_deg,voltage_V\n60,0.226\n90,0.466\n120,0.776\n150,1.043\n180,1.324\n");
  write_text(dir / "log.csv", "time_s,voltage_V\n0,0.5\n0.1,1.0\n");
  const Result r = arthro("goniometer-fit " + (dir / "cal.csv").string() + " --convert " + (dir / "log.csv").string() + " --out " + (dir / "angles.csv").string() +
                          " --json " + (dir / "g.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(read_bytes(dir / "g.json"));
  EXPECT_NEAR(j["slope_deg_per_V"].get<double>(), 108.0687, 1e-3);
  const std::string angles = read_bytes(dir / "angles.csv");
  EXPECT_NE(angles.find("time_s,voltage_V,angle_deg"), std::string::npos);
  EXPECT_NE(angles.find("0.1,1.0,145.1800"), std::string::npos) << angles;  // 108.0687 * 1.0 + 37.1113
  write_text(dir / "bad.csv", "angle_deg,voltage_V\n60,abc\n90,0.4\n");
  const Result bad = arthro("goniometer-fit " + (dir / "bad.csv").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("bad.csv:line 2"), std::string::npos) << bad.out;
}

TEST(Cli, camera_calibrate_writes_a_camera_file_that_laxity_reads) {
  TempDir dir;
  const std::string photos = std::string(ARTHRO_SOURCE_DIR) + "/tests/data/images/ocvcontrib_charuco_calib_img_0";
  const Result r = arthro("camera-calibrate " + photos + "0.jpg " + photos + "1.jpg " + photos + "2.jpg " + photos +
                          "3.jpg --board charuco:5x7:40:20:DICT_6X6_250 --out " + (dir / "cam.yml").string() + " --json " + (dir / "c.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(read_bytes(dir / "c.json"));
  EXPECT_LE(j["reprojection_error_px"].get<double>(), 0.5);
  EXPECT_EQ(j["images_used"].size(), 4u);
  EXPECT_NE(read_bytes(dir / "cam.yml").find("camera_matrix"), std::string::npos);
  // The 640x480 camera does not fit other photo sizes: laxity refuses it before measuring.
  const Result wrong = arthro("camera-calibrate " + photos + "0.jpg --board charuco:5x7:40:20:DICT_6X6_250 --out " + (dir / "one.yml").string());
  EXPECT_EQ(wrong.code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "one.yml"));
  EXPECT_EQ(arthro("camera-calibrate " + photos + "0.jpg --board charuco:5x7 --out " + (dir / "x.yml").string()).code, 2);
}

}  // namespace
}  // namespace arthro::test
