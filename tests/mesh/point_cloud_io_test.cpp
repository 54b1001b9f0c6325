#include "mesh/point_cloud_io.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "common/error.h"
#include "support/temp_dir.h"

namespace arthro::mesh {
namespace {

using test::TempDir;
using test::write_text;

PointCloud read(const std::filesystem::path& p, LengthUnit unit = LengthUnit::mm) {
  Progress progress;
  return read_point_cloud(p, unit, progress);
}

// Asserts reading `p` throws InputError whose message contains every fragment.
void expect_input_error(const std::filesystem::path& p, std::initializer_list<const char*> fragments) {
  try {
    read(p);
    FAIL() << "no error for " << p;
  } catch (const InputError& e) {
    for (const char* f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what() << " lacks '" << f << "'";
  }
}

PointCloud sample_cloud() {
  PointCloud c;
  c.P.resize(4, 3);
  c.P << 0.001, 0.002, 0.003, -0.01, 0.02, 0.5, 0.1, 0.2, 0.3, 1e-5, -2e-5, 3e-5;
  c.N.resize(4, 3);
  c.N << 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.6, 0.8, 0;
  return c;
}

TEST(XyzReader, reads_comments_whitespace_commas_and_normals) {
  TempDir dir;
  write_text(dir / "a.xyz", "# scan\n1 2 3 0 0 1\n\t4,5,6, 0,0,2  # trailing comment\r\n\n7 8 9 1 0 0\n");
  const PointCloud c = read(dir / "a.xyz");
  ASSERT_EQ(c.size(), 3);
  ASSERT_TRUE(c.has_normals());
  EXPECT_DOUBLE_EQ(c.P(1, 0), 4e-3);  // mm -> m
  EXPECT_DOUBLE_EQ(c.N(1, 2), 1.0);   // normals normalised
}

TEST(XyzReader, rejects_nan_with_line_number) {
  TempDir dir;
  write_text(dir / "a.xyz", "1 2 3\n4 nan 6\n");
  expect_input_error(dir / "a.xyz", {"a.xyz", "line 2", "nan"});
}

TEST(XyzReader, rejects_inconsistent_columns_and_empty_files) {
  TempDir dir;
  write_text(dir / "a.xyz", "1 2 3\n4 5\n");
  expect_input_error(dir / "a.xyz", {"line 2", "3 columns"});
  write_text(dir / "b.xyz", "");
  expect_input_error(dir / "b.xyz", {"b.xyz", "empty"});
  write_text(dir / "c.xyz", "# only a comment\n");
  expect_input_error(dir / "c.xyz", {"no points"});
}

TEST(XyzReader, rejects_zero_normal) {
  TempDir dir;
  write_text(dir / "a.xyz", "1 2 3 0 0 0\n");
  expect_input_error(dir / "a.xyz", {"point 0", "normal"});
}

TEST(PointCloudWriters, xyz_and_ply_round_trip) {
  TempDir dir;
  const PointCloud c = sample_cloud();
  for (const char* name : {"r.xyz", "r.ply"}) {
    write_point_cloud(dir / name, c, LengthUnit::mm);
    const PointCloud back = read(dir / name);
    ASSERT_EQ(back.size(), c.size()) << name;
    EXPECT_LT((back.P - c.P).cwiseAbs().maxCoeff(), 1e-9) << name;
    EXPECT_LT((back.N - c.N.rowwise().normalized()).cwiseAbs().maxCoeff(), 1e-8) << name;
  }
}

TEST(PlyReader, reads_ascii_and_big_endian_float) {
  TempDir dir;
  write_text(dir / "a.ply", "ply\nformat ascii 1.0\ncomment x\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n");
  EXPECT_EQ(read(dir / "a.ply").size(), 2);
  std::string be = "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (float v : {1.0f, 2.0f, 3.0f}) {
    unsigned char b[4];
    std::memcpy(b, &v, 4);
    for (int i = 3; i >= 0; --i) be.push_back(static_cast<char>(b[i]));
  }
  write_text(dir / "b.ply", be);
  const PointCloud c = read(dir / "b.ply");
  ASSERT_EQ(c.size(), 1);
  EXPECT_DOUBLE_EQ(c.P(0, 2), 3e-3);
}

TEST(PlyReader, header_that_lies_about_count_is_refused_before_reading) {
  TempDir dir;
  write_text(dir / "a.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty double x\nproperty double y\nproperty double z\nend_header\n" + std::string(24, '\0'));
  expect_input_error(dir / "a.ply", {"a.ply", "1000000000"});
}

// Regression (fuzz_point_cloud, CI of issue 6): a face list typed float held 1e30, and casting it
// to an index was undefined behaviour (UBSan). Now an InputError naming the byte.
TEST(PlyReader, float_list_entry_that_is_no_index_is_refused) {
  TempDir dir;
  std::string body(12, '\0');
  body += '\x03';
  const float entries[3] = {0.0f, 1e30f, 0.5f};
  body.append(reinterpret_cast<const char*>(entries), sizeof entries);
  write_text(dir / "a.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                            "element face 1\nproperty list uchar float vertex_indices\nend_header\n" + body);
  expect_input_error(dir / "a.ply", {"a.ply", "byte", "not a vertex index"});
}

TEST(PlyReader, truncated_binary_names_the_byte) {
  TempDir dir;
  write_text(dir / "a.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n" + std::string(30, '\0'));
  expect_input_error(dir / "a.ply", {"a.ply", "byte"});
}

TEST(PcdReader, reads_the_pcl_bunny_ascii_with_normals) {
  const PointCloud c = read(test::source_path("tests/data/pointclouds/pcl_bun0.pcd"), LengthUnit::m);
  EXPECT_EQ(c.size(), 397);
  EXPECT_TRUE(c.has_normals());
}

TEST(PcdReader, reads_the_lzf_compressed_milk_carton_like_its_xyz) {
  const PointCloud c = read(test::source_path("tests/data/pointclouds/pcl_milk.pcd"), LengthUnit::m);
  ASSERT_EQ(c.size(), 13704);
  // The first point of the decoded XYZ copy (shared/data): -0.1316076 -0.2095429 0.772
  EXPECT_NEAR(c.P(0, 0), -0.1316076, 1e-6);
  EXPECT_NEAR(c.P(0, 1), -0.2095429, 1e-6);
  EXPECT_NEAR(c.P(0, 2), 0.772, 1e-6);
}

TEST(PcdReader, rejects_truncated_binary_and_lying_width) {
  TempDir dir;
  const std::string header = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 10\nHEIGHT 1\nPOINTS 10\nDATA binary\n";
  write_text(dir / "a.pcd", header + std::string(12, '\0'));
  expect_input_error(dir / "a.pcd", {"a.pcd", "truncated"});
  write_text(dir / "b.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n");
  expect_input_error(dir / "b.pcd", {"POINTS = 2"});
}

TEST(PcdReader, drops_nan_points_with_a_warning) {
  TempDir dir;
  write_text(dir / "a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\nnan nan nan\n");
  Progress progress;
  const PointCloud c = read_point_cloud(dir / "a.pcd", LengthUnit::mm, progress);
  EXPECT_EQ(c.size(), 1);
  ASSERT_EQ(progress.warnings().size(), 1u);
  EXPECT_NE(progress.warnings()[0].find("dropped 1 NaN"), std::string::npos);
}

std::string iges_line(const std::string& data, char section, int seq) {
  std::string line = data;
  line.resize(72, ' ');
  line += section;
  std::string n = std::to_string(seq);
  line += std::string(7 - n.size(), ' ') + n;
  return line + "\n";
}

TEST(IgesReader, reads_point_entities_with_fortran_exponents) {
  TempDir dir;
  std::string text = iges_line("FaroArm export", 'S', 1) + iges_line("1H,,1H;,", 'G', 1) +
                     iges_line("     116       1       0       0       0       0       0       000000000", 'D', 1) +
                     iges_line("     116       0       0       1       0                               0", 'D', 2) +
                     iges_line("116,1.5D1,2.0,-3.25E0,0;", 'P', 1) + iges_line("116,4.,5.,6.,0;", 'P', 2) +
                     iges_line("S      1G      1D      2P      2", 'T', 1);
  write_text(dir / "a.igs", text);
  const PointCloud c = read(dir / "a.igs");
  ASSERT_EQ(c.size(), 2);
  EXPECT_DOUBLE_EQ(c.P(0, 0), 15e-3);
  EXPECT_DOUBLE_EQ(c.P(0, 2), -3.25e-3);
}

TEST(IgesReader, rejects_bad_coordinate_naming_the_line) {
  TempDir dir;
  write_text(dir / "a.igs", iges_line("S", 'S', 1) + iges_line("116,1.0,abc,3.0,0;", 'P', 1));
  expect_input_error(dir / "a.igs", {"a.igs", "line 2", "abc"});
}

TEST(OffReader, reads_vertices_of_an_off_point_set) {
  TempDir dir;
  write_text(dir / "a.off", "OFF\n# comment\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n");
  EXPECT_EQ(read(dir / "a.off").size(), 3);
  write_text(dir / "b.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n");
  expect_input_error(dir / "b.off", {"b.off", "2 of 3 vertices"});
}

TEST(PointCloudReader, unknown_extension_and_missing_file) {
  TempDir dir;
  write_text(dir / "a.foo", "1 2 3\n");
  expect_input_error(dir / "a.foo", {"unknown point cloud format"});
  expect_input_error(dir / "missing.xyz", {"missing.xyz", "no such file"});
}

TEST(PointCloudReader, warns_when_a_bone_looks_like_metres) {
  TempDir dir;
  write_text(dir / "a.xyz", "0 0 0\n0.3 0.02 0.01\n");
  Progress progress;
  read_point_cloud(dir / "a.xyz", LengthUnit::mm, progress);
  ASSERT_EQ(progress.warnings().size(), 1u);
  EXPECT_NE(progress.warnings()[0].find("--units m"), std::string::npos);
}


// Regression (fuzz_point_cloud): an OFF header line holding only a vertical tab passed the
// blank-line check but split into no tokens, and the reader indexed the first one.
TEST(OffReader, whitespace_only_header_line_is_an_error_not_a_crash) {
  test::TempDir dir;
  test::write_text(dir / "a.off", "\v\n \n");
  EXPECT_THROW(read_point_cloud(dir / "a.off", LengthUnit::mm, *std::make_unique<Progress>()), InputError);
}


// Regression (fuzz_point_cloud): a PCD header key without its value ("HEIGHT" alone) threw
// std::out_of_range instead of an InputError naming the line.
TEST(PcdReader, header_key_without_value_names_the_line) {
  TempDir dir;
  write_text(dir / "a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n");
  expect_input_error(dir / "a.pcd", {"a.pcd", "line 5"});
}


// Regression (fuzz_point_cloud, AddressSanitizer heap-buffer-overflow): COUNT 0 for z left z out
// of the binary record size while the decoder still read it, past the end of the data.
TEST(PcdReader, zero_count_field_is_refused) {
  test::TempDir dir;
  test::write_text(dir / "a.pcd", "FIELDS x y z\nSIZE 8 4 4\nTYPE F F F\nCOUNT 1 1 0\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n" + std::string(24, '\0'));
  Progress progress;
  EXPECT_THROW(read_point_cloud(dir / "a.pcd", LengthUnit::mm, progress), InputError);
}


// Regression (fuzz_point_cloud, plateau run of 2026-12-13: std::length_error out of the reader):
// a header with neither POINTS nor WIDTH took the point count as WIDTH x HEIGHT = -1 x 1 and
// reserved 2^64 - 1 points.
TEST(PcdReader, header_without_points_or_width_names_the_file_and_line) {
  TempDir dir;
  write_text(dir / "a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nDATA ascii\n1 2 3\n");
  expect_input_error(dir / "a.pcd", {"a.pcd", "line 4", "neither POINTS nor WIDTH"});
}

}  // namespace
}  // namespace arthro::mesh
