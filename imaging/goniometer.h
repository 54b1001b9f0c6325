#pragma once
// Goniometer calibration: the least-squares line from potentiometer voltage to flexion angle
// (thesis table 6.2 and equation 6.16), and conversion of voltage logs with it.
#include <vector>

#include "common/csv.h"

namespace arthro::imaging {

struct GoniometerFit {
  double slope_deg_per_V = 0, intercept_deg = 0;
  std::vector<double> voltage_V, angle_deg, residual_deg;  ///< residual = measured - fitted
  double rms_residual_deg = 0, max_residual_deg = 0;
  double angle(double volts) const { return slope_deg_per_V * volts + intercept_deg; }
};

/// Fits angle = slope * voltage + intercept to the columns angle_deg and voltage_V.
/// InputError for missing columns, fewer than 2 rows, or all voltages equal.
GoniometerFit fit_goniometer(const CsvTable& table);

}  // namespace arthro::imaging
