#include "sim/contact_law.h"

#include <cmath>

#include "common/error.h"

namespace arthro::sim {

ContactLawKind parse_contact_law(const std::string& name, const std::string& key) {
  if (name == "linear") return ContactLawKind::linear;
  if (name == "nonlinear") return ContactLawKind::nonlinear;
  throw InputError(key + ": unknown contact law '" + name + "' (expected linear or nonlinear)");
}

std::string contact_law_name(ContactLawKind kind) { return kind == ContactLawKind::linear ? "linear" : "nonlinear"; }

double aggregate_modulus(double E, double nu) { return (1.0 - nu) * E / ((1.0 + nu) * (1.0 - 2.0 * nu)); }

ContactLaw contact_law(const CartilageLayer& a, const CartilageLayer& b, ContactLawKind kind) {
  for (const CartilageLayer* l : {&a, &b}) {
    if (!(l->thickness_m > 0) || !std::isfinite(l->thickness_m)) throw InputError("cartilage thickness must be positive, got " + std::to_string(l->thickness_m * 1e3) + " mm");
    if (!(l->modulus_Pa > 0) || !std::isfinite(l->modulus_Pa)) throw InputError("cartilage modulus must be positive, got " + std::to_string(l->modulus_Pa * 1e-6) + " MPa");
    if (!(l->poisson_ratio >= 0 && l->poisson_ratio < 0.5)) throw InputError("cartilage Poisson ratio must be in [0, 0.5), got " + std::to_string(l->poisson_ratio));
  }
  const double ka = aggregate_modulus(a.modulus_Pa, a.poisson_ratio) / a.thickness_m;
  const double kb = aggregate_modulus(b.modulus_Pa, b.poisson_ratio) / b.thickness_m;
  ContactLaw law;
  law.kind = kind;
  law.h_m = a.thickness_m + b.thickness_m;
  law.K_Pa = ka * kb / (ka + kb) * law.h_m;
  return law;
}

double ContactLaw::pressure_Pa(double d) const {
  if (!(d > 0)) return 0.0;
  const double x = d / h_m;
  if (kind == ContactLawKind::linear) return K_Pa * x;
  if (x <= kNonlinearCap) return -K_Pa * std::log1p(-x);
  const double c = kNonlinearCap;
  return K_Pa * (-std::log1p(-c) + (x - c) / (1.0 - c));
}

double ContactLaw::stiffness_Pa_per_m(double d) const {
  if (!(d > 0)) return 0.0;
  const double x = d / h_m;
  if (kind == ContactLawKind::linear) return K_Pa / h_m;
  return K_Pa / h_m / (1.0 - std::min(x, kNonlinearCap));
}

double ContactLaw::energy_J_per_m2(double d) const {
  if (!(d > 0)) return 0.0;
  const double x = d / h_m;
  if (kind == ContactLawKind::linear) return 0.5 * K_Pa * h_m * x * x;
  // h K [(1 - x) ln(1 - x) + x] up to the cap, then the tangent pressure's integral.
  auto curve = [&](double s) { return h_m * K_Pa * ((1.0 - s) * std::log1p(-s) + s); };
  if (x <= kNonlinearCap) return curve(x);
  const double c = kNonlinearCap, t = x - c;
  return curve(c) + h_m * K_Pa * (-std::log1p(-c) * t + 0.5 * t * t / (1.0 - c));
}

}  // namespace arthro::sim
