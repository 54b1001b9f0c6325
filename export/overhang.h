#pragma once
// Overhangs a powder-bed or extrusion printer cannot build without support: downward-facing
// surfaces flatter than a limit angle, grouped into connected regions. Faces on the build plate
// (at the part's lowest point) are supported by it and not counted.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::exporter {

struct OverhangRegion {
  std::int64_t faces = 0;
  double area_m2 = 0.0;
  double flattest_rad = 0.0;  ///< smallest angle between a face of the region and the horizontal
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();  ///< centre of that flattest face [m]
};

struct OverhangCheck {
  double max_overhang_rad = 0.0;  ///< surfaces flatter than this (facing down) need support
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  double area_m2 = 0.0;           ///< all unsupported overhang area
  std::vector<OverhangRegion> regions;  ///< largest first, at most max_regions
  std::int64_t region_count = 0;
};

/// `up` is the build direction (normalised here); `max_overhang_rad` in (0, pi/2): a face whose
/// outward normal points down and whose plane is within this angle of the horizontal is an
/// overhang. Faces within `plate_tolerance_m` of the lowest point rest on the plate.
/// InputError for a zero or non-finite direction or an angle outside (0, 90) deg.
OverhangCheck check_overhangs(const TriMesh& mesh, const Eigen::Vector3d& up, double max_overhang_rad, int max_regions = 20,
                              double plate_tolerance_m = 0.05e-3);

}  // namespace arthro::exporter
