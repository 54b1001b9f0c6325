#pragma once
// Writing a printable part: binary or ASCII STL, 3MF, OBJ and PLY, with the arthro version and
// the parameter hash in the file, atomically and with the same bytes for the same input.
#include <filesystem>
#include <string>

#include "common/tri_mesh.h"
#include "common/units.h"

namespace arthro::exporter {

enum class PartFormat { stl, stl_ascii, three_mf, obj, ply };

/// The format a file name asks for: .stl (binary), .3mf, .obj, .ply. InputError otherwise.
PartFormat part_format(const std::filesystem::path& path, bool ascii_stl = false);

struct PartWriteOptions {
  LengthUnit unit = LengthUnit::mm;  ///< unit of the written coordinates (3MF records it)
  bool ascii_stl = false;            ///< .stl as ASCII instead of binary
  /// Hash of the parameters the part was made from ("" for none), written into the header.
  std::string parameter_hash;
  /// Name of the part (3MF object name, ASCII STL solid name).
  std::string name = "part";
};

/// The header line written into the file: "arthro VERSION" plus " params HASH16" when a
/// parameter hash is given (first 16 hex digits; fits the 80-byte binary STL header).
std::string part_header(const PartWriteOptions& options);

/// Writes `mesh` [m] to `path` in the format its extension names, atomically (a failed write
/// leaves no file). 3MF is written directly: an OPC zip (deflated, fixed timestamps) with the
/// core-spec model in the given unit.
void write_part(const std::filesystem::path& path, const TriMesh& mesh, const PartWriteOptions& options = {});

/// The bytes of a 3MF package of `mesh` (what write_part writes for .3mf).
std::string three_mf_bytes(const TriMesh& mesh, const PartWriteOptions& options);

}  // namespace arthro::exporter
