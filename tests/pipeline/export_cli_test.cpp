// `arthro repair`, `arthro implant` and `arthro export batch` as scripts use them: exit codes,
// messages naming file and place, no partial outputs, determinism, resume.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "support/cli_test.h"

namespace arthro::test {
namespace {

std::string data(const std::string& name) { return source_path("tests/data/defective_stl/" + name).string(); }

TEST(RepairCli, repairs_two_inconsistent_bodies_and_reports_the_contract_keys) {
  TempDir dir;
  const Result r = arthro("repair " + data("trimesh_multibody.stl") + " --out " + (dir / "mb.stl").string() + " --json " + (dir / "r.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = read_json(dir / "r.json");
  for (const char* key : {"fixes", "closed_manifold", "self_intersections", "volume_change_rel"}) EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j["closed_manifold"].get<bool>());
  EXPECT_EQ(j["self_intersections"].get<int>(), 0);
  EXPECT_GT(j["fixes"]["faces_reoriented"].get<int>(), 0);
  EXPECT_EQ(j["output"]["sha256"].get<std::string>().size(), 64u);
}

TEST(RepairCli, an_unrepairable_mesh_exits_1_with_the_reason_and_no_part) {
  TempDir dir;
  const Result r = arthro("repair " + data("trimesh_soup.stl") + " --out " + (dir / "s.stl").string() + " --json " + (dir / "r.json").string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("trimesh_soup.stl: cannot be repaired into a printable part"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "s.stl"));
  const auto j = read_json(dir / "r.json");  // the report says what remains
  EXPECT_FALSE(j["printable"].get<bool>());
  EXPECT_TRUE(j["output"].is_null());
}

TEST(RepairCli, a_profile_violation_exits_1_naming_where) {
  TempDir dir;
  // The sample humerus has a 0.7 mm wall (olecranon fossa) where EBM needs 0.8 mm.
  const std::string in = source_path("samples/elbow/truth/humerus_truth.stl").string();
  const Result ebm = arthro("repair " + in + " --out " + (dir / "h.stl").string() + " --profile ebm_ti6al4v");
  EXPECT_EQ(ebm.code, 1) << ebm.out;
  EXPECT_NE(ebm.out.find("wall: 0.699 mm < 0.800 mm"), std::string::npos) << ebm.out;
  EXPECT_FALSE(fs::exists(dir / "h.stl"));
  EXPECT_EQ(arthro("repair " + in + " --out " + (dir / "h.stl").string() + " --profile ebm_ti6al4v --min-wall-mm 0.65").code, 0);
  EXPECT_EQ(arthro("repair " + in + " --out " + (dir / "x.stl").string() + " --min-wall-mm 0.65").code, 2);  // override without profile
}

TEST(RepairCli, same_input_same_bytes) {
  TempDir dir;
  ASSERT_EQ(arthro("repair " + data("trimesh_multibody.stl") + " --out " + (dir / "a.3mf").string()).code, 0);
  ASSERT_EQ(arthro("repair " + data("trimesh_multibody.stl") + " --out " + (dir / "b.3mf").string()).code, 0);
  EXPECT_TRUE(read_bytes(dir / "a.3mf") == read_bytes(dir / "b.3mf"));
}

TEST(RepairCli, bad_mesh_files_exit_2_naming_file_and_place_and_write_nothing) {
  TempDir dir;
  const fs::path out = dir / "o.stl";
  std::string lying(84, '\0');  // binary STL announcing 1000 triangles with none present
  lying[80] = static_cast<char>(0xE8);
  lying[81] = 0x03;
  write_text(dir / "lying.stl", lying);
  write_text(dir / "nan.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 nan 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid x\n");
  write_text(dir / "empty.stl", "");
  write_text(dir / "zero.stl", "solid x\nendsolid x\n");
  write_text(dir / "junk.obj", "this is not a mesh\n\x01\x02\x03\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"lying.stl", "lying.stl:byte 80"}, {"nan.stl", "nan.stl:line 5"}, {"empty.stl", "empty.stl"}, {"zero.stl", "zero.stl"}, {"junk.obj", "junk.obj:line 1"}};
  for (const auto& [file, where] : cases) {
    const Result r = arthro("repair " + (dir / file).string() + " --out " + out.string() + " --json " + (dir / "r.json").string());
    EXPECT_EQ(r.code, 2) << file << ": " << r.out;
    EXPECT_NE(r.out.find(where), std::string::npos) << file << ": " << r.out;
    EXPECT_FALSE(fs::exists(out)) << file;
    EXPECT_FALSE(fs::exists(dir / "r.json")) << file;
  }
}

TEST(ImplantCli, defaults_print_the_shape_make_reads) {
  TempDir dir;
  for (const char* family : {"distal_humerus", "radial_head"}) {
    const Result d = arthro(std::string("implant defaults --family ") + family);
    ASSERT_EQ(d.code, 0) << d.out;
    EXPECT_NE(d.out.find(std::string("family: ") + family), std::string::npos);
    write_text(dir / "p.yaml", d.out);
    const Result m = arthro("implant make " + (dir / "p.yaml").string() + " --out " + (dir / "i.stl").string() + " --json " + (dir / "r.json").string() +
                            " --profile ebm_ti6al4v");
    ASSERT_EQ(m.code, 0) << m.out;
    const auto j = read_json(dir / "r.json");
    EXPECT_TRUE(j["closed_manifold"].get<bool>());
    EXPECT_EQ(j["self_intersections"].get<int>(), 0);
    EXPECT_EQ(j["parameter_hash"].get<std::string>().size(), 64u);
    EXPECT_NE(read_bytes(dir / "i.stl").find(j["parameter_hash"].get<std::string>().substr(0, 16)), std::string::npos);
  }
}

TEST(ImplantCli, bad_parameter_files_exit_2_naming_file_line_and_key) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"family: distal_humerus\nparameters:\n  capitellum_sagital_radius_mm: 12\n", "line 3"},
      {"family: distal_humerus\nparameters:\n  thickness_mm: {value: 3, unit: in}\n", "unit"},
      {"family: distal_humerus\nparameters:\n  trochlear_width_mm: 40\n", "trochlear_width_mm"},
      {"family: distal_humerus\nparameters:\n  trochlear_width_mm: wide\n", "expected a number"},
      {"family: distal_humerus\nparameters:\n  trochlear_sulcus_radius_mm: 12.9\n", "ridges cross"},
      {"family: hip_stem\n", "hip_stem"},
      {"", "empty"},
  };
  for (const auto& [text, expect] : cases) {
    write_text(dir / "p.yaml", text);
    const Result r = arthro("implant make " + (dir / "p.yaml").string() + " --out " + (dir / "i.stl").string());
    EXPECT_EQ(r.code, 2) << text << r.out;
    EXPECT_NE(r.out.find("p.yaml"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(expect), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "i.stl"));
  }
  write_text(dir / "p.yaml", "family: distal_humerus\nparameters:\n  capitellum_sagital_radius_mm: 12\n");
  EXPECT_NE(arthro("implant make " + (dir / "p.yaml").string() + " --out " + (dir / "i.stl").string()).out.find("did you mean 'parameters.capitellum_sagittal_radius_mm'"),
            std::string::npos);
}

const char* kTable =
    "name,capitellum_sagittal_radius_mm,trochlear_sulcus_radius_mm,thickness_mm\n"
    "a,11.0,8.5,3\n"
    "b,12.0,9.0,2.5\n"
    "c,10.5,8.0,3.5\n";

TEST(BatchCli, makes_one_part_per_row_with_a_manifest_and_resumes) {
  TempDir dir;
  write_text(dir / "t.csv", kTable);
  const std::string cmd = "export batch " + (dir / "t.csv").string() + " --out " + (dir / "out").string() + " --edge-mm 1";
  const Result first = arthro(cmd + " --jobs 2");
  ASSERT_EQ(first.code, 0) << first.out;
  const auto m = read_json(dir / "out" / "manifest.json");
  ASSERT_EQ(m["rows"].size(), 3u);
  for (const auto& row : m["rows"]) {
    EXPECT_EQ(row["status"], "valid");
    EXPECT_TRUE(fs::exists(dir / "out" / row["file"].get<std::string>()));
    EXPECT_GT(row["min_thickness_mm"].get<double>(), 2.4);
  }
  EXPECT_TRUE(fs::exists(dir / "out" / "manifest.csv"));
  const std::string manifest = read_bytes(dir / "out" / "manifest.json"), part_b = read_bytes(dir / "out" / "b.stl");

  // Resume: everything is reused; a deleted part is made again with the same bytes.
  const Result again = arthro(cmd);
  EXPECT_EQ(again.code, 0);
  EXPECT_NE(again.out.find("(3 resumed)"), std::string::npos) << again.out;
  fs::remove(dir / "out" / "b.stl");
  const Result redo = arthro(cmd + " --jobs 1");
  EXPECT_NE(redo.out.find("(2 resumed)"), std::string::npos) << redo.out;
  EXPECT_TRUE(read_bytes(dir / "out" / "b.stl") == part_b) << "b.stl differs after being made again";
  EXPECT_EQ(read_bytes(dir / "out" / "manifest.json"), manifest);
}

TEST(BatchCli, a_failing_row_is_reported_and_does_not_stop_the_others) {
  TempDir dir;
  // Only row b's 1.2 mm shell is thinner than a 1.5 mm minimum wall.
  write_text(dir / "t.csv", "name,thickness_mm\na,3\nb,1.2\nc,3.5\n");
  const Result r = arthro("export batch " + (dir / "t.csv").string() + " --out " + (dir / "out").string() +
                          " --edge-mm 1 --profile ebm_ti6al4v --min-wall-mm 1.5");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("1 of 3 variants failed; first: b (line 3)"), std::string::npos) << r.out;
  const auto m = read_json(dir / "out" / "manifest.json");
  EXPECT_EQ(m["rows"][1]["status"], "failed");
  EXPECT_FALSE(fs::exists(dir / "out" / "b.stl"));
  EXPECT_TRUE(fs::exists(dir / "out" / "a.stl"));
  EXPECT_TRUE(fs::exists(dir / "out" / "c.stl"));
}

TEST(ImplantCli, overhang_check_when_asked_fails_naming_where_and_writes_nothing) {
  TempDir dir;
  ASSERT_EQ(run_command(std::string(ARTHRO_BINARY) + " implant defaults --family radial_head > " + (dir / "p.yaml").string()).code, 0);
  // Head up (the dish on top): its underside rests on the plate, nothing overhangs.
  const std::string make = "implant make " + (dir / "p.yaml").string() + " --max-overhang-deg 45 --json " + (dir / "r.json").string() + " --out ";
  ASSERT_EQ(arthro(make + (dir / "up.stl").string() + " --build-direction 0 0 1").code, 0);
  EXPECT_TRUE(read_json(dir / "r.json")["overhangs"]["ok"].get<bool>());
  // Upside down, the dish faces the plate: an unsupported overhang above it.
  const Result down = arthro(make + (dir / "down.stl").string() + " --build-direction 0 0 -1");
  EXPECT_EQ(down.code, 1) << down.out;
  EXPECT_NE(down.out.find("unsupported overhang"), std::string::npos) << down.out;
  EXPECT_FALSE(fs::exists(dir / "down.stl"));
  EXPECT_FALSE(read_json(dir / "r.json")["overhangs"]["ok"].get<bool>());
  EXPECT_EQ(arthro(make + (dir / "x.stl").string() + " --max-overhang-deg 95").code, 2);
  EXPECT_EQ(arthro(make + (dir / "x.stl").string() + " --build-direction 0 0 0").code, 2);
}

TEST(BatchCli, killed_mid_run_leaves_only_complete_parts_and_resumes_to_the_same_result) {
  TempDir dir;
  std::string table = "name,thickness_mm\n";
  for (int i = 0; i < 8; ++i) table += "v" + std::to_string(i) + "," + std::to_string(2.0 + 0.2 * i) + "\n";
  write_text(dir / "t.csv", table);
  const std::string args = " export batch " + (dir / "t.csv").string() + " --edge-mm 0.4 --jobs 1 -q --out ";
  ASSERT_EQ(arthro(args + (dir / "whole").string()).code, 0);
  // kill -9 part-way through (wherever it lands: the checks hold for any point).
  const auto killed = run_command("(" + std::string(ARTHRO_BINARY) + args + (dir / "cut").string() + " & pid=$!; sleep 0.8; kill -9 $pid; wait $pid)");
  EXPECT_NE(killed.code, 0);
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir / "cut", ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() == ".stl") {  // a part that exists is complete: the uninterrupted run's bytes
      EXPECT_TRUE(read_bytes(entry.path()) == read_bytes(dir / "whole" / name)) << name;
    }
    EXPECT_NE(name, "manifest.json");  // written only at the end
  }
  const Result resumed = arthro(args + (dir / "cut").string() + " --json -");
  ASSERT_EQ(resumed.code, 0) << resumed.out;
  EXPECT_TRUE(read_bytes(dir / "cut" / "manifest.json") == read_bytes(dir / "whole" / "manifest.json"));
  EXPECT_TRUE(read_bytes(dir / "cut" / "manifest.csv") == read_bytes(dir / "whole" / "manifest.csv"));
  for (const auto& entry : fs::directory_iterator(dir / "cut"))
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  for (const auto& entry : fs::directory_iterator(dir / "cut" / "rows"))
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
}

TEST(BatchCli, bad_tables_exit_2_naming_file_line_and_column_before_writing) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"name,capitellum_radius_mm\na,11\n", "t.csv:line 1: column 'capitellum_radius_mm'"},
      {"name,thickness_mm\na,3\nb,9\n", "t.csv:line 3"},
      {"name,thickness_mm\na,3\nb,thick\n", "t.csv:line 3"},
      {"name,thickness_mm\na,3\na,2\n", "also the name on line 2"},
      {"name,thickness_mm\n../x,3\n", "not a file name"},
      {"name,thickness_mm\n", "no rows"},
      {"", "t.csv"},
  };
  for (const auto& [text, expect] : cases) {
    write_text(dir / "t.csv", text);
    const Result r = arthro("export batch " + (dir / "t.csv").string() + " --out " + (dir / "out").string());
    EXPECT_EQ(r.code, 2) << text << r.out;
    EXPECT_NE(r.out.find(expect), std::string::npos) << text << r.out;
    EXPECT_FALSE(fs::exists(dir / "out")) << text;
  }
}

}  // namespace
}  // namespace arthro::test
