#pragma once
// Least-squares fit of an implant family to a native articular surface: the anatomic starting
// point of the optimisation and, through the fitted axis, its reference.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "mesh/implant/family.h"
#include "mesh/implant/install.h"

namespace arthro::optimize {

struct FitSettings {
  std::vector<std::string> free;   ///< parameters the fit may change (empty: all)
  int max_evaluations = 3000;
  /// Trimmed least squares: after each round, points farther than max(trim_floor_m,
  /// trim_factor × RMS) from the fitted surface (bone beside the articular surface) are dropped.
  int rounds = 3;
  double trim_factor = 2.5;
  double trim_floor_m = 0.5e-3;
};

struct FitResult {
  std::vector<double> values;      ///< all parameters, in the family's order
  double rms_m = 0.0, max_m = 0.0; ///< over the points kept
  int points_used = 0, points_given = 0;
  int evaluations = 0;
};

/// Fits `family` to points of the native articular surface (bone frame B [m]), the family frame
/// placed by `placement`, starting from `start` (bounds and the family's check hold throughout).
/// InputError for an unknown free parameter or fewer points than parameters.
FitResult fit_family(const mesh::implant::Family& family, const std::vector<Eigen::Vector3d>& points_B,
                     const mesh::implant::Placement& placement, const std::vector<double>& start, const FitSettings& settings = {});

}  // namespace arthro::optimize
