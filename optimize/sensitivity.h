#pragma once
// Sensitivity analysis of a model y = f(x) (k factors, m outputs), independent of what f is:
// the design (which points to evaluate), deterministic slices of it for cluster job arrays, and
// the analysis of the evaluated outputs.
//   local  — central finite differences at the nominal point: derivatives, elasticities
//            (dy/dx · x0/y0) and range-normalised effects (dy/dx · (upper − lower)).
//   morris — elementary effects on r one-at-a-time trajectories over a p-level grid
//            (Morris 1991; μ* of Campolongo 2007), in output units per full factor range; μ*'s
//            interval from resampling the trajectories (how many are enough to rank by it).
//   sobol  — first-order and total indices from Saltelli's A, B, A_B^(i) design (Saltelli
//            2010 first-order, Jansen 1999 total estimators), confidence intervals by bootstrap.
//   pce    — the same indices from a polynomial chaos expansion (Legendre polynomials of total
//            degree ≤ p, fitted by least squares on a Latin hypercube; Sudret 2008): exact for
//            the surrogate, far fewer points than Saltelli's estimators on a smooth model; the
//            surrogate's leave-one-out Q² says how far to trust them, and the intervals come
//            from refitting on bootstrap resamples of the points.
#include <cstdint>
#include <string>
#include <vector>

namespace arthro::optimize {

enum class SensitivityMethod { local, morris, sobol, pce };

/// "local", "morris", "sobol", "pce"; InputError naming the choices otherwise.
SensitivityMethod parse_sensitivity_method(const std::string& name);
std::string method_name(SensitivityMethod method);

struct Factor {
  std::string name;
  double lower = 0.0, upper = 1.0;
  double nominal = 0.5;  ///< the local method's point (e.g. the optimum)
};

struct StudySettings {
  SensitivityMethod method = SensitivityMethod::sobol;
  int samples = 256;          ///< sobol: base sample N (N·(k+2) points); morris: trajectories r (r·(k+1) points); pce: points
  int degree = 3;             ///< pce: total degree of the expansion
  int levels = 4;             ///< morris grid levels p (even)
  double step_fraction = 0.01;  ///< local: finite-difference step as a fraction of the factor range
  std::uint64_t seed = 1;
  int bootstrap = 1000;       ///< bootstrap resamples for the confidence intervals (morris: of μ*)
  double confidence = 0.95;
};

/// The points to evaluate (physical factor values, one row per point) and the study's identity:
/// the hash of its settings and factors, carried by every shard so slices of different studies
/// are never merged.
struct Design {
  std::vector<Factor> factors;
  StudySettings settings;
  std::vector<std::vector<double>> points;
  std::string hash;
};

/// InputError for an empty factor list, lower >= upper, a nominal outside the bounds (local), or
/// settings out of range (samples < 2, odd or < 2 levels, step_fraction outside (0, 0.5]; pce:
/// degree outside 1..12, or samples not above the expansion's number of terms).
Design make_design(const std::vector<Factor>& factors, const StudySettings& settings);

/// "i/N" (1-based i, as a job array numbers them); InputError naming the text otherwise.
struct Shard {
  int index = 1, count = 1;
};
Shard parse_shard(const std::string& text);

/// The points of shard `shard` of a design of `n` points: every index ≡ shard.index − 1 (mod
/// shard.count), so slices are balanced and the partition depends only on n and N.
std::vector<std::size_t> shard_points(std::size_t n, const Shard& shard);

/// Outputs of the design's points: y[point][output]; NaN marks a failed evaluation.
struct Evaluations {
  std::vector<std::string> outputs;
  std::vector<std::vector<double>> y;
};

struct FactorEffect {
  std::string factor, output;
  // local
  double derivative = 0.0;   ///< output units per factor unit
  double elasticity = 0.0;   ///< NaN when the nominal factor value or the output is zero
  double range_effect = 0.0; ///< derivative × (upper − lower)
  // morris
  double mu = 0.0, mu_star = 0.0, sigma = 0.0;
  double mu_star_low = 0.0, mu_star_high = 0.0;  ///< bootstrap interval of μ* over the trajectories
  int effects = 0;           ///< elementary effects used (trajectories without a failed point)
  // sobol, pce
  double first = 0.0, first_low = 0.0, first_high = 0.0;
  double total = 0.0, total_low = 0.0, total_high = 0.0;
};

struct SensitivityResult {
  SensitivityMethod method = SensitivityMethod::sobol;
  std::vector<FactorEffect> effects;  ///< output-major: every factor of output 0, then output 1, ...
  std::vector<double> nominal_output; ///< local: y at the nominal point
  std::vector<double> output_variance;///< sobol: variance of each output over A and B; pce: the expansion's variance
  int failed_points = 0;              ///< points whose evaluation failed (NaN)
  int samples_used = 0;               ///< sobol: base rows without a failed point; morris: trajectories; pce: points fitted
  // pce
  int terms = 0;                      ///< polynomials in the expansion
  std::vector<double> loo_q2;         ///< per output: 1 − (leave-one-out squared error / variance of the output)
  std::vector<double> output_mean;    ///< per output: the expansion's mean (its constant term)
  int bootstrap_rank_deficient = 0;   ///< resamples left out of the intervals: too few distinct points to fit
};

/// The number of polynomials of total degree ≤ degree in k variables: C(k + degree, degree).
std::size_t pce_terms(std::size_t k, int degree);

/// InputError when `evaluations` does not match the design (point count, ragged rows) and
/// ProcessError when too few points succeeded to estimate anything.
SensitivityResult analyse(const Design& design, const Evaluations& evaluations);

/// The Ishigami function (a = 7, b = 0.1 unless given) on x ∈ [−π, π]^3 and its exact Sobol
/// indices: the standard check of variance-based estimators.
double ishigami(const std::vector<double>& x, double a = 7.0, double b = 0.1);
struct ExactIndices {
  std::vector<double> first, total;
};
ExactIndices ishigami_indices(double a = 7.0, double b = 0.1);

}  // namespace arthro::optimize
