#include "pipeline/config.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "pipeline/internal/report_json.h"
#include "support/temp_dir.h"

namespace arthro::pipeline {
namespace {

using test::TempDir;
using test::write_text;

std::string error_of(const std::filesystem::path& file) {
  mesh::ScanToSurfaceConfig c;
  try {
    load_config(file, c);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, reads_values_in_their_file_units) {
  TempDir dir;
  write_text(dir / "c.yaml", "cleanup:\n  grid_cell_mm: 0.5\nreconstruct:\n  method: advancing_front\n  angle_deg: 25\ndecimate:\n  target_faces: 1234\n  roi:\n    spheres:\n      - {centre_mm: [1, 2, 3], radius_mm: 4}\n");
  mesh::ScanToSurfaceConfig c;
  load_config(dir / "c.yaml", c);
  EXPECT_DOUBLE_EQ(c.cleanup.grid_cell_m, 0.5e-3);
  EXPECT_EQ(c.reconstruct.method, mesh::ReconstructionMethod::advancing_front);
  EXPECT_NEAR(c.reconstruct.angle_rad, 25 * 3.14159265358979 / 180, 1e-12);
  EXPECT_EQ(c.decimate.target_faces, 1234);
  ASSERT_EQ(c.decimate.roi.spheres.size(), 1u);
  EXPECT_DOUBLE_EQ(c.decimate.roi.spheres[0].centre_m.y(), 2e-3);
  EXPECT_DOUBLE_EQ(c.decimate.roi.spheres[0].radius_m, 4e-3);
}

TEST(Config, unknown_key_names_file_line_and_suggests) {
  TempDir dir;
  write_text(dir / "c.yaml", "decimate:\n  target_face: 100\n");
  const std::string e = error_of(dir / "c.yaml");
  EXPECT_NE(e.find("c.yaml:line 2"), std::string::npos) << e;
  EXPECT_NE(e.find("decimate.target_face"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'decimate.target_faces'"), std::string::npos) << e;
}

TEST(Config, a_key_given_twice_is_refused_naming_both_lines) {
  TempDir dir;
  write_text(dir / "c.yaml", "decimate:\n  target_faces: 100\n  roi_weight: 10\n  target_faces: 200\n");
  const std::string e = error_of(dir / "c.yaml");
  EXPECT_NE(e.find("c.yaml:line 4"), std::string::npos) << e;
  EXPECT_NE(e.find("'decimate.target_faces' appears twice (first on line 2)"), std::string::npos) << e;
}

TEST(Config, wrong_type_and_out_of_range_are_rejected_with_the_value) {
  TempDir dir;
  write_text(dir / "a.yaml", "smooth:\n  iterations: many\n");
  EXPECT_NE(error_of(dir / "a.yaml").find("'many'"), std::string::npos);
  write_text(dir / "b.yaml", "cleanup:\n  outlier_neighbors: -5\n");
  EXPECT_NE(error_of(dir / "b.yaml").find("-5 is outside"), std::string::npos);
  write_text(dir / "c.yaml", "reconstruct:\n  method: marching\n");
  EXPECT_NE(error_of(dir / "c.yaml").find("expected one of poisson, advancing_front"), std::string::npos);
  write_text(dir / "d.yaml", "smooth:\n  iterations: 2.5\n");
  EXPECT_NE(error_of(dir / "d.yaml").find("integer"), std::string::npos);
  write_text(dir / "e.yaml", "- a\n- b\n");
  EXPECT_NE(error_of(dir / "e.yaml").find("mapping"), std::string::npos);
  write_text(dir / "f.yaml", "cleanup: [\n");
  EXPECT_NE(error_of(dir / "f.yaml").find("not valid YAML"), std::string::npos);
}

TEST(Config, printed_defaults_load_back_unchanged) {
  TempDir dir;
  const mesh::ScanToSurfaceConfig defaults;
  write_text(dir / "d.yaml", config_defaults_yaml(defaults));
  mesh::ScanToSurfaceConfig loaded;
  loaded.decimate.target_faces = 1;
  load_config(dir / "d.yaml", loaded);
  EXPECT_EQ(config_json(loaded), config_json(defaults));
}

TEST(Config, nearest_key_only_suggests_close_words) {
  EXPECT_EQ(nearest_key("itrations", {"iterations", "lambda"}), "iterations");
  EXPECT_EQ(nearest_key("colour", {"iterations", "lambda"}), "");
}

}  // namespace
}  // namespace arthro::pipeline
