#pragma once
// Ligament force-strain law of Blankevoort et al. 1991: no force when slack, a quadratic toe
// region up to the strain eps_t, then linear. Both joint models use it; eps_t = 0 is a linear
// tension-only spring.
namespace arthro::sim {

/// Tension [N] at length `length_m` of a ligament with slack length `slack_m`, stiffness
/// `k_N_per_strain` [N per unit strain] and toe strain `toe_strain` (>= 0):
///   eps = (L - L0) / L0;  0 for eps <= 0;  k eps^2 / (2 eps_t) for eps < eps_t;  k (eps - eps_t / 2) beyond.
double blankevoort_tension(double length_m, double slack_m, double k_N_per_strain, double toe_strain);

/// The law's elastic energy [J] (integral of the tension over the length): the potential the
/// equilibrium model minimises. Its derivative in the length is blankevoort_tension.
double blankevoort_energy(double length_m, double slack_m, double k_N_per_strain, double toe_strain);

/// d tension / d length [N/m].
double blankevoort_stiffness(double length_m, double slack_m, double k_N_per_strain, double toe_strain);

}  // namespace arthro::sim
