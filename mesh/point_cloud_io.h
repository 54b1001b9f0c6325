#pragma once
// Reading and writing scanned point clouds.
#include <filesystem>

#include "common/progress.h"
#include "common/tri_mesh.h"
#include "common/units.h"

namespace arthro::mesh {

/// Reads a point cloud, chosen by extension:
///   .xyz/.txt/.asc  "x y z [nx ny nz]" per line, '#' comments, any whitespace or commas
///   .ply            ASCII or binary (little/big endian), any scalar type, optional normals
///   .pcd            DATA ascii, binary or binary_compressed (LZF); NaN points (PCL's "no
///                   return") are dropped and counted in a warning
///   .off            vertices only (NOFF normals kept)
///   .igs/.iges      point entities (type 116), as written by FaroArm digitizers
/// Coordinates are in `unit` and converted to metres. Normals are normalised; a zero normal
/// is an error. Throws InputError naming file and line/byte on any malformed input.
PointCloud read_point_cloud(const std::filesystem::path& path, LengthUnit unit, Progress& progress);

/// The same, from the bytes of a file: `name` gives the format (by its extension) and is the
/// file name used in error messages.
PointCloud read_point_cloud_bytes(const std::string& bytes, const std::string& name, LengthUnit unit, Progress& progress);

/// Writes .xyz (ASCII, 9 significant digits) or .ply (binary little endian, doubles), in
/// `unit`, atomically. Normals are written when the cloud has them.
void write_point_cloud(const std::filesystem::path& path, const PointCloud& cloud, LengthUnit unit);

/// Warns through `progress` when a bone-sized object of this extent was more likely written in
/// another unit than the one it was read with (a 0.3-unit humerus is probably in metres).
void warn_if_unit_looks_wrong(const Eigen::MatrixX3d& points_m, LengthUnit read_as,
                              const std::string& file, Progress& progress);

}  // namespace arthro::mesh
