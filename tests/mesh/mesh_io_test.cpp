#include "mesh/mesh_io.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <fstream>
#include <sstream>

#include "common/error.h"
#include "mesh/topology.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

namespace arthro::mesh {
namespace {

using test::TempDir;
using test::write_text;

void expect_input_error(const std::filesystem::path& p, std::initializer_list<const char*> fragments) {
  try {
    read_mesh(p, LengthUnit::mm);
    FAIL() << "no error for " << p;
  } catch (const InputError& e) {
    for (const char* f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what() << " lacks '" << f << "'";
  }
}

// Base64 as VTK writes binary DataArrays.
std::string base64(const std::string& raw) {
  static const char* c = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < raw.size(); i += 3) {
    const unsigned n = (static_cast<unsigned char>(raw[i]) << 16) | (i + 1 < raw.size() ? static_cast<unsigned char>(raw[i + 1]) << 8 : 0) |
                       (i + 2 < raw.size() ? static_cast<unsigned char>(raw[i + 2]) : 0);
    out += c[(n >> 18) & 63];
    out += c[(n >> 12) & 63];
    out += i + 1 < raw.size() ? c[(n >> 6) & 63] : '=';
    out += i + 2 < raw.size() ? c[n & 63] : '=';
  }
  return out;
}

// A one-triangle PolyData file whose three arrays are the given encoded blocks.
std::string vtp_triangle(const std::string& points, const std::string& connectivity, const std::string& offsets, const char* root_attributes) {
  return std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" byte_order=\"LittleEndian\" ") + root_attributes +
         ">\n<PolyData><Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\">\n<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"binary\">" +
         points + "</DataArray></Points>\n<Polys><DataArray type=\"Int32\" Name=\"connectivity\" format=\"binary\">" + connectivity +
         "</DataArray><DataArray type=\"Int32\" Name=\"offsets\" format=\"binary\">" + offsets + "</DataArray></Polys></Piece></PolyData></VTKFile>\n";
}

TEST(MeshIo, every_format_round_trips_a_sphere) {
  TempDir dir;
  const TriMesh sphere = test::sphere(0.01, 2);
  for (const char* name : {"s.stl", "s_ascii.stl", "s.ply", "s.obj", "s.off"}) {
    MeshWriteOptions options;
    options.ascii_stl = std::string(name) == "s_ascii.stl";
    write_mesh(dir / name, sphere, options);
    const TriMesh back = read_mesh(dir / name, LengthUnit::mm);
    ASSERT_EQ(back.num_faces(), sphere.num_faces()) << name;
    ASSERT_EQ(back.num_vertices(), sphere.num_vertices()) << name;  // STL corners merged back
    EXPECT_TRUE(topology(back).closed_manifold()) << name;
    EXPECT_NEAR(signed_volume(back), signed_volume(sphere), 1e-6 * signed_volume(sphere)) << name;
  }
}

TEST(MeshIo, written_bytes_are_deterministic) {
  TempDir dir;
  const TriMesh sphere = test::sphere(0.01, 2);
  for (const char* name : {"a.stl", "a.ply", "a.obj"}) {
    write_mesh(dir / name, sphere);
    const std::string first = test::read_bytes(dir / name);
    write_mesh(dir / name, sphere);
    EXPECT_EQ(first, test::read_bytes(dir / name)) << name;
  }
}

TEST(MeshIo, units_convert_at_the_boundary) {
  TempDir dir;
  write_text(dir / "a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_DOUBLE_EQ(read_mesh(dir / "a.obj", LengthUnit::mm).V(1, 0), 1e-3);
  EXPECT_DOUBLE_EQ(read_mesh(dir / "a.obj", LengthUnit::in).V(1, 0), 0.0254);
}

TEST(StlReader, binary_count_that_does_not_match_size_is_refused) {
  TempDir dir;
  std::string stl(84 + 50, '\0');
  const std::uint32_t lie = 5;
  std::memcpy(&stl[80], &lie, 4);
  write_text(dir / "a.stl", stl);
  expect_input_error(dir / "a.stl", {"a.stl", "byte 80", "5 triangles"});
}

TEST(StlReader, ascii_nan_and_truncation_name_the_line) {
  TempDir dir;
  write_text(dir / "a.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 nan 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n");
  expect_input_error(dir / "a.stl", {"a.stl", "line 5"});
  write_text(dir / "b.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n");
  expect_input_error(dir / "b.stl", {"b.stl", "truncated"});
}

TEST(StlReader, too_short_file_and_zero_faces) {
  TempDir dir;
  write_text(dir / "a.stl", "abc");
  expect_input_error(dir / "a.stl", {"too short"});
  std::string empty(84, '\0');
  write_text(dir / "b.stl", empty);
  expect_input_error(dir / "b.stl", {"no faces"});
}

TEST(ObjReader, negative_indices_polygons_and_undefined_vertices) {
  TempDir dir;
  write_text(dir / "a.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n");
  EXPECT_EQ(read_mesh(dir / "a.obj", LengthUnit::mm).num_faces(), 2);
  write_text(dir / "b.obj", "v 0 0 0\nf 1 2 3\n");
  expect_input_error(dir / "b.obj", {"b.obj", "line 2"});
}

TEST(PlyMeshReader, face_index_out_of_range) {
  TempDir dir;
  write_text(dir / "a.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  expect_input_error(dir / "a.ply", {"face 0", "index 7"});
}

TEST(VtpReader, reads_the_opensim_humerus) {
  const TriMesh m = read_mesh(test::source_path("samples/elbow/bones/arm_r_humerus.vtp"), LengthUnit::m);
  EXPECT_EQ(m.num_vertices(), 309);
  EXPECT_EQ(m.num_faces(), 588);
}

TEST(VtpReader, reads_base64_binary_arrays) {
  TempDir dir;
  // Uncompressed: base64 of [UInt32 byte count][values].
  auto block = [](const void* data, std::uint32_t size) {
    std::string raw(4 + size, '\0');
    std::memcpy(&raw[0], &size, 4);
    std::memcpy(&raw[4], data, size);
    return base64(raw);
  };
  const float pts[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::int32_t conn[3] = {0, 1, 2}, offs[1] = {3};
  write_text(dir / "a.vtp", vtp_triangle(block(pts, sizeof pts), block(conn, sizeof conn), block(offs, sizeof offs), ""));
  const TriMesh m = read_mesh(dir / "a.vtp", LengthUnit::m);
  ASSERT_EQ(m.num_faces(), 1);
  EXPECT_DOUBLE_EQ(m.V(1, 0), 1.0);
}

TEST(VtpReader, reads_zlib_compressed_binary_arrays) {
  TempDir dir;
  // VTK's layout: base64(header [1 block, block size, last size, compressed size]) followed by
  // base64(compressed block).
  auto block = [](const void* data, std::uint32_t size) {
    uLongf csize = compressBound(size);
    std::string packed(csize, '\0');
    compress(reinterpret_cast<Bytef*>(packed.data()), &csize, static_cast<const Bytef*>(data), size);
    packed.resize(csize);
    const std::uint32_t header[4] = {1, size, size, static_cast<std::uint32_t>(csize)};
    return base64(std::string(reinterpret_cast<const char*>(header), sizeof header)) + base64(packed);
  };
  const float pts[9] = {0, 0, 0, 2, 0, 0, 0, 2, 0};
  const std::int32_t conn[3] = {0, 1, 2}, offs[1] = {3};
  write_text(dir / "z.vtp", vtp_triangle(block(pts, sizeof pts), block(conn, sizeof conn), block(offs, sizeof offs), "compressor=\"vtkZLibDataCompressor\""));
  const TriMesh m = read_mesh(dir / "z.vtp", LengthUnit::m);
  ASSERT_EQ(m.num_faces(), 1);
  EXPECT_DOUBLE_EQ(m.V(2, 1), 2.0);
}

TEST(VtpReader, truncated_file_is_refused) {
  TempDir dir;
  const std::string text = test::read_bytes(test::source_path("samples/elbow/bones/arm_r_ulna.vtp"));
  write_text(dir / "a.vtp", text.substr(0, text.size() / 2));
  EXPECT_THROW(read_mesh(dir / "a.vtp", LengthUnit::m), InputError);
}

// Regression (fuzz_mesh, plateau run of 2026-12-13; UBSan float-cast-overflow): an ASCII
// connectivity entry of 2.2e88 was cast to a 32-bit index before any range check.
TEST(VtpReader, a_connectivity_entry_that_is_no_index_names_the_file) {
  TempDir dir;
  const std::string vtp = R"(<?xml version="1.0"?>
<VTKFile type="PolyData" byte_order="LittleEndian">
<PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0</DataArray></Points>
<Polys><DataArray type="Int32" Name="connectivity" format="ascii">0 1 %</DataArray><DataArray type="Int32" Name="offsets" format="ascii">3</DataArray></Polys>
</Piece></PolyData></VTKFile>
)";
  for (const char* entry : {"2.2e88", "1.5", "-1"}) {
    std::string text = vtp;
    text.replace(text.find('%'), 1, entry);
    write_text(dir / "a.vtp", text);
    expect_input_error(dir / "a.vtp", {"a.vtp", "line 5", "connectivity entry 2", "not a vertex index"});
  }
}

TEST(AssimpReader, reads_a_collada_triangle) {
  TempDir dir;
  write_text(dir / "a.dae", R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
 <asset><unit meter="1"/><up_axis>Z_UP</up_axis></asset>
 <library_geometries><geometry id="g"><mesh>
  <source id="p"><float_array id="pa" count="9">0 0 0 1 0 0 0 1 0</float_array>
   <technique_common><accessor source="#pa" count="3" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
  <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
  <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
 </mesh></geometry></library_geometries>
 <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
 <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)");
  const TriMesh m = read_mesh(dir / "a.dae", LengthUnit::mm);
  EXPECT_EQ(m.num_faces(), 1);
}

TEST(MeshIo, unknown_extensions_are_input_errors) {
  TempDir dir;
  write_text(dir / "a.xyz2", "x");
  expect_input_error(dir / "a.xyz2", {"unknown mesh format"});
  EXPECT_THROW(write_mesh(dir / "a.vtk", test::sphere(1, 0)), InputError);
}

}  // namespace
}  // namespace arthro::mesh
