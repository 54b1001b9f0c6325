#include "imaging/goniometer.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace arthro::imaging {

GoniometerFit fit_goniometer(const CsvTable& t) {
  const int ca = t.column("angle_deg"), cv = t.column("voltage_V");
  if (ca < 0 || cv < 0) throw InputError(t.file, "line 1", "needs columns angle_deg and voltage_V");
  if (t.rows.size() < 2) throw InputError(t.file, "", "needs at least 2 rows to fit a line");
  GoniometerFit f;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    f.angle_deg.push_back(t.number(r, ca));
    f.voltage_V.push_back(t.number(r, cv));
  }
  const double n = static_cast<double>(f.voltage_V.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < f.voltage_V.size(); ++i) mx += f.voltage_V[i] / n, my += f.angle_deg[i] / n;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < f.voltage_V.size(); ++i) {
    sxx += (f.voltage_V[i] - mx) * (f.voltage_V[i] - mx);
    sxy += (f.voltage_V[i] - mx) * (f.angle_deg[i] - my);
  }
  if (!(sxx > 1e-24)) throw InputError(t.file, "", "all voltages are equal: no line to fit");
  f.slope_deg_per_V = sxy / sxx;
  f.intercept_deg = my - f.slope_deg_per_V * mx;
  double ss = 0;
  for (std::size_t i = 0; i < f.voltage_V.size(); ++i) {
    const double r = f.angle_deg[i] - f.angle(f.voltage_V[i]);
    f.residual_deg.push_back(r);
    ss += r * r;
    f.max_residual_deg = std::max(f.max_residual_deg, std::abs(r));
  }
  f.rms_residual_deg = std::sqrt(ss / n);
  return f;
}

}  // namespace arthro::imaging
