#include "export/write_part.h"

#include <gtest/gtest.h>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/sha256.h"
#include "common/version.h"
#include "mesh/mesh_io.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

namespace arthro::exporter {
namespace {

using test::TempDir;

TriMesh part() { return test::sphere(0.012, 3); }

TEST(WritePart, same_mesh_same_bytes_in_every_format) {
  TempDir dir;
  PartWriteOptions o;
  o.parameter_hash = sha256_hex("p");
  for (const char* name : {"a.stl", "a.3mf", "a.obj", "a.ply"}) {
    write_part(dir / (std::string("1") + name), part(), o);
    write_part(dir / (std::string("2") + name), part(), o);
    EXPECT_TRUE(test::read_bytes(dir / (std::string("1") + name)) == test::read_bytes(dir / (std::string("2") + name))) << name;
  }
}

TEST(WritePart, binary_stl_header_names_the_version_and_parameter_hash) {
  TempDir dir;
  PartWriteOptions o;
  o.parameter_hash = sha256_hex("p");
  write_part(dir / "a.stl", part(), o);
  const std::string bytes = test::read_bytes(dir / "a.stl");
  ASSERT_GE(bytes.size(), 84u);
  const std::string header = bytes.substr(0, 80);
  EXPECT_EQ(header.rfind("arthro " + std::string(kVersion) + " params " + o.parameter_hash.substr(0, 16), 0), 0u) << header;
  EXPECT_NE(header.rfind("solid", 0), 0u);  // a binary STL must not look like ASCII
  EXPECT_EQ(bytes.size(), 84u + 50u * static_cast<std::size_t>(part().num_faces()));
}

TEST(WritePart, every_format_reads_back_to_the_same_mesh) {
  TempDir dir;
  const TriMesh m = part();
  for (const char* name : {"a.stl", "b.3mf", "c.obj", "d.ply"}) {
    write_part(dir / name, m, {});
    const TriMesh back = mesh::read_mesh(dir / name, LengthUnit::mm);
    EXPECT_EQ(back.num_faces(), m.num_faces()) << name;
    EXPECT_EQ(back.num_vertices(), m.num_vertices()) << name;
    EXPECT_NEAR((back.V.colwise().sum() - m.V.colwise().sum()).norm() / static_cast<double>(m.num_vertices()), 0, 1e-8) << name;
  }
  PartWriteOptions ascii;
  ascii.ascii_stl = true;
  write_part(dir / "e.stl", m, ascii);
  EXPECT_EQ(test::read_bytes(dir / "e.stl").rfind("solid arthro", 0), 0u);
  EXPECT_EQ(mesh::read_mesh(dir / "e.stl", LengthUnit::mm).num_faces(), m.num_faces());
}

TEST(WritePart, three_mf_records_its_unit_and_is_a_zip_package) {
  PartWriteOptions o;
  o.unit = LengthUnit::in;
  const std::string bytes = three_mf_bytes(part(), o);
  EXPECT_EQ(bytes.substr(0, 4), std::string("PK\x03\x04", 4));
  EXPECT_NE(bytes.find("[Content_Types].xml"), std::string::npos);
  EXPECT_NE(bytes.find("3D/3dmodel.model"), std::string::npos);
  EXPECT_NE(bytes.find(std::string("PK\x05\x06", 4)), std::string::npos);  // end of central directory
  TempDir dir;
  write_part(dir / "in.3mf", part(), o);
  // The reader takes the package's own unit, whatever the caller assumes: the same size back.
  for (const LengthUnit assumed : {LengthUnit::mm, LengthUnit::in, LengthUnit::m}) {
    const TriMesh back = mesh::read_mesh(dir / "in.3mf", assumed);
    EXPECT_NEAR(back.V.col(0).maxCoeff(), part().V.col(0).maxCoeff(), 1e-9);
    EXPECT_NEAR(back.V.col(2).minCoeff(), part().V.col(2).minCoeff(), 1e-9);
  }
  // And the numbers in the file are inches: 25.4 mm is 1 in the package.
  o.unit = LengthUnit::mm;
  write_part(dir / "mm.3mf", part(), o);
  EXPECT_NEAR(mesh::read_mesh(dir / "mm.3mf", LengthUnit::in).V.col(0).maxCoeff(), part().V.col(0).maxCoeff(), 1e-9);
  const std::string in_bytes = test::read_bytes(dir / "in.3mf"), mm_bytes = test::read_bytes(dir / "mm.3mf");
  EXPECT_NE(in_bytes, mm_bytes);
}

TEST(WritePart, a_3mf_that_is_not_a_zip_package_is_an_input_error_naming_the_file) {
  TempDir dir;
  write_file_atomic((dir / "broken.3mf").string(), "PK\x03\x04 not really a package");
  try {
    mesh::read_mesh(dir / "broken.3mf", LengthUnit::mm);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.3mf"), std::string::npos) << e.what();
  }
}

TEST(WritePart, unknown_extension_is_an_input_error_and_writes_nothing) {
  TempDir dir;
  EXPECT_THROW(write_part(dir / "a.step", part(), {}), InputError);
  EXPECT_EQ(dir.entries(), 0);
}

}  // namespace
}  // namespace arthro::exporter
