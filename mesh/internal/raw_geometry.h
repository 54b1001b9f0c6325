#pragma once
// What a file reader returns before units and validation: flat arrays in file units.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace arthro::mesh::internal {

struct RawGeometry {
  std::vector<std::array<double, 3>> positions;  // file units
  std::vector<std::array<double, 3>> normals;    // empty, or one per position
  std::vector<std::array<std::int32_t, 3>> faces;  // triangles (polygons fan-split)
};

/// PLY, ASCII or binary (little/big endian), any scalar types; reads the vertex element
/// (x, y, z and optional nx, ny, nz) and the face element (vertex_indices / vertex_index).
RawGeometry read_ply(const std::string& bytes, const std::string& file);
/// OFF, NOFF and COFF (colours ignored).
RawGeometry read_off(const std::string& bytes, const std::string& file);
/// Checks every face index is within the positions; InputError naming the face otherwise.
void check_face_indices(const RawGeometry& raw, const std::string& file);

/// Coordinates beyond this magnitude (file units: 10 km in millimetres) are a corrupt file or
/// wrong units, not a bone: CGAL's predicates and the simulation would overflow on them.
inline constexpr double kMaxCoordinate = 1e7;
/// InputError naming the first position (`what` + index) that is not finite or is beyond
/// kMaxCoordinate, and the value.
void check_coordinates(const RawGeometry& raw, const std::string& file, const char* what);

}  // namespace arthro::mesh::internal
