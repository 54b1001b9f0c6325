#include "sim/ligament_law.h"

namespace arthro::sim {

double blankevoort_tension(double L, double L0, double k, double et) {
  const double e = (L - L0) / L0;
  if (!(e > 0)) return 0.0;
  if (e < et) return 0.5 * k * e * e / et;
  return k * (e - 0.5 * et);
}

double blankevoort_energy(double L, double L0, double k, double et) {
  // The integral over the length of the tension: L0 times the integral over the strain.
  const double e = (L - L0) / L0;
  if (!(e > 0)) return 0.0;
  if (e < et) return L0 * k * e * e * e / (6.0 * et);
  return L0 * k * (et * et / 6.0 + 0.5 * (e * e - et * et) - 0.5 * et * (e - et));
}

double blankevoort_stiffness(double L, double L0, double k, double et) {
  const double e = (L - L0) / L0;
  if (!(e > 0)) return 0.0;
  if (e < et) return k * e / (et * L0);
  return k / L0;
}

}  // namespace arthro::sim
