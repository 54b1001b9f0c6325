#pragma once
// Reading and writing triangle meshes.
#include <filesystem>
#include <string>

#include "common/tri_mesh.h"
#include "common/units.h"

namespace arthro::mesh {

/// Reads a triangle mesh, chosen by extension: .stl (ASCII or binary, identical corner
/// positions merged), .ply, .obj, .off, .vtp (VTK PolyData, ASCII or base64 binary, raw or
/// zlib-compressed), and through assimp .dae, .fbx, .x, .gltf, .glb, .3ds, .3mf. Polygons are fan
/// triangulated. Coordinates are in `unit` and converted to metres (a .3mf package is in its own
/// unit, the model's `unit` attribute, millimetres when absent). Throws InputError naming
/// the file and line/byte on malformed input, and for a file with no faces unless
/// `allow_no_faces` (then a PLY/OFF/OBJ point set comes back as vertices only).
TriMesh read_mesh(const std::filesystem::path& path, LengthUnit unit, bool allow_no_faces = false);

/// The same from the bytes of a file, for the formats arthro parses itself (stl, ply, obj, off,
/// vtp): `name` gives the format by its extension and is the file name in error messages.
TriMesh read_mesh_bytes(const std::string& bytes, const std::string& name, LengthUnit unit, bool allow_no_faces = false);

struct MeshWriteOptions {
  LengthUnit unit = LengthUnit::mm;  ///< unit of the written coordinates
  bool ascii_stl = false;            ///< STL only: ASCII instead of binary
  std::string header = "arthro";     ///< STL header / PLY and OBJ comment (80 bytes max in STL)
};

/// Writes .stl (binary by default), .ply (binary little endian), .obj or .off atomically, with
/// deterministic bytes for the same mesh and options.
void write_mesh(const std::filesystem::path& path, const TriMesh& mesh, const MeshWriteOptions& options = {});

}  // namespace arthro::mesh
