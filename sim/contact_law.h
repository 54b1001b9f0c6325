#pragma once
// Articular contact as an elastic foundation on the cartilage layers (Bei & Fregly 2004;
// Blankevoort et al. 1991): the pressure at a point of the surface follows from the overlap d of
// the two cartilage surfaces over their summed thickness h. Both joint models use this law.
#include <string>

namespace arthro::sim {

enum class ContactLawKind {
  linear,     ///< p = K d / h
  nonlinear,  ///< p = -K ln(1 - d / h): stiffens without bound as the layers are crushed
};

/// "linear", "nonlinear"; InputError naming `key` and the choices otherwise.
ContactLawKind parse_contact_law(const std::string& name, const std::string& key);
std::string contact_law_name(ContactLawKind kind);

/// One bone's articular cartilage.
struct CartilageLayer {
  double thickness_m = 0.0015;
  double modulus_Pa = 10e6;     ///< Young's modulus E: 5-10 MPa in published knee models
  double poisson_ratio = 0.45;  ///< nu < 0.5 (0.5 makes the layer incompressible: K infinite)
};

/// K = (1 - nu) E / ((1 + nu)(1 - 2 nu)) [Pa]: the layer's confined-compression modulus.
double aggregate_modulus(double modulus_Pa, double poisson_ratio);

/// The law of a pair of layers. Layers of different stiffness act as springs in series
/// (k_i = K_i / h_i, k = k1 k2 / (k1 + k2)), written as one K = k h over h = h1 + h2.
///
/// The nonlinear law's pressure grows without bound as d -> h; beyond d = kNonlinearCap h it
/// continues along its tangent, so the energy stays twice differentiable and finite however
/// deep the overlap (a solver's trial step can overshoot).
struct ContactLaw {
  ContactLawKind kind = ContactLawKind::linear;
  double K_Pa = 0.0;
  double h_m = 0.0;
  static constexpr double kNonlinearCap = 0.9;

  double pressure_Pa(double overlap_m) const;        ///< 0 for overlap <= 0
  double stiffness_Pa_per_m(double overlap_m) const; ///< dp/dd
  double energy_J_per_m2(double overlap_m) const;    ///< integral of p over the overlap
};

ContactLaw contact_law(const CartilageLayer& a, const CartilageLayer& b, ContactLawKind kind);

}  // namespace arthro::sim
