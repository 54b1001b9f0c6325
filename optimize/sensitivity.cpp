#include "optimize/sensitivity.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Dense>

#include "common/error.h"
#include "common/number_text.h"
#include "common/random.h"
#include "common/sha256.h"

namespace arthro::optimize {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::size_t points_per_group(const Design& d) {
  const std::size_t k = d.factors.size();
  switch (d.settings.method) {
    case SensitivityMethod::local: return 2;
    case SensitivityMethod::morris: return k + 1;
    case SensitivityMethod::sobol: return k + 2;
    case SensitivityMethod::pce: return 1;
  }
  return 1;
}

bool finite_row(const std::vector<double>& y) {
  return std::all_of(y.begin(), y.end(), [](double v) { return std::isfinite(v); });
}

double mean(const std::vector<double>& v) {
  return v.empty() ? kNaN : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

// Sobol first-order (Saltelli 2010) and total (Jansen) estimators over the base rows `rows`
// of output o; ya, yb, yab[i] per base row.
struct SobolSums {
  std::vector<double> first, total;
};
SobolSums sobol_indices(const std::vector<double>& ya, const std::vector<double>& yb, const std::vector<std::vector<double>>& yab,
                        const std::vector<std::size_t>& rows) {
  const std::size_t k = yab.size();
  double sum = 0, sum2 = 0;
  for (std::size_t j : rows) {
    sum += ya[j] + yb[j];
    sum2 += ya[j] * ya[j] + yb[j] * yb[j];
  }
  const double n2 = 2.0 * static_cast<double>(rows.size());
  const double f0 = sum / n2;
  const double variance = sum2 / n2 - f0 * f0;
  SobolSums s{std::vector<double>(k, kNaN), std::vector<double>(k, kNaN)};
  if (!(variance > 0)) return s;
  for (std::size_t i = 0; i < k; ++i) {
    double first = 0, total = 0;
    for (std::size_t j : rows) {
      first += yb[j] * (yab[i][j] - ya[j]);
      total += (ya[j] - yab[i][j]) * (ya[j] - yab[i][j]);
    }
    s.first[i] = first / static_cast<double>(rows.size()) / variance;
    s.total[i] = total / (2.0 * static_cast<double>(rows.size())) / variance;
  }
  return s;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// Factor i's indices from the whole sample and their percentile intervals from the bootstrap's.
void set_indices(FactorEffect& e, const SobolSums& full, std::size_t i, const std::vector<double>& first_bs, const std::vector<double>& total_bs,
                 double tail) {
  e.first = full.first[i];
  e.total = full.total[i];
  e.first_low = percentile(first_bs, tail);
  e.first_high = percentile(first_bs, 1.0 - tail);
  e.total_low = percentile(total_bs, tail);
  e.total_high = percentile(total_bs, 1.0 - tail);
}

// The expansion's multi-indices: every α in N^k with |α| ≤ degree, by total degree, then
// lexicographically (so the constant comes first and the order depends on k and degree alone).
std::vector<std::vector<int>> multi_indices(std::size_t k, int degree) {
  std::vector<std::vector<int>> out;
  std::vector<int> a(k, 0);
  for (int total = 0; total <= degree; ++total) {
    // Every composition of `total` into k parts, first part largest first.
    auto fill = [&](auto&& self, std::size_t i, int left) -> void {
      if (i + 1 == k) {
        a[i] = left;
        out.push_back(a);
        return;
      }
      for (int v = left; v >= 0; --v) {
        a[i] = v;
        self(self, i + 1, left - v);
      }
    };
    fill(fill, 0, total);
  }
  return out;
}

// Legendre polynomials orthonormal for the uniform measure on [−1, 1]: sqrt(2n + 1) P_n(u),
// n = 0..degree.
std::vector<double> legendre_orthonormal(double u, int degree) {
  std::vector<double> p(static_cast<std::size_t>(degree) + 1);
  p[0] = 1.0;
  if (degree >= 1) p[1] = u;
  for (int n = 1; n < degree; ++n) p[n + 1] = ((2.0 * n + 1.0) * u * p[n] - n * p[n - 1]) / (n + 1.0);
  for (int n = 0; n <= degree; ++n) p[n] *= std::sqrt(2.0 * n + 1.0);
  return p;
}

// The basis evaluated at the design's points `rows`: one row per point, one column per multi-index.
Eigen::MatrixXd pce_basis(const Design& d, const std::vector<std::size_t>& rows, const std::vector<std::vector<int>>& alpha) {
  const std::size_t k = d.factors.size();
  const int degree = d.settings.degree;
  Eigen::MatrixXd psi(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(alpha.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::vector<std::vector<double>> p(k);
    for (std::size_t i = 0; i < k; ++i) {
      const Factor& f = d.factors[i];
      p[i] = legendre_orthonormal(2.0 * (d.points[rows[r]][i] - f.lower) / (f.upper - f.lower) - 1.0, degree);
    }
    for (std::size_t t = 0; t < alpha.size(); ++t) {
      double v = 1.0;
      for (std::size_t i = 0; i < k; ++i) v *= p[i][static_cast<std::size_t>(alpha[t][i])];
      psi(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(t)) = v;
    }
  }
  return psi;
}

// First-order and total indices of an orthonormal expansion: the share of its variance (the sum of
// the non-constant squared coefficients) carried by the terms in factor i alone / with factor i.
SobolSums pce_indices(const Eigen::VectorXd& c, const std::vector<std::vector<int>>& alpha) {
  const std::size_t k = alpha.front().size();
  SobolSums s{std::vector<double>(k, 0.0), std::vector<double>(k, 0.0)};
  double variance = 0;
  for (std::size_t t = 1; t < alpha.size(); ++t) {
    const double c2 = c(static_cast<Eigen::Index>(t)) * c(static_cast<Eigen::Index>(t));
    variance += c2;
    int active = 0;
    std::size_t only = 0;
    for (std::size_t i = 0; i < k; ++i)
      if (alpha[t][i] > 0) {
        ++active;
        only = i;
        s.total[i] += c2;
      }
    if (active == 1) s.first[only] += c2;
  }
  for (std::size_t i = 0; i < k; ++i) {
    s.first[i] = variance > 0 ? s.first[i] / variance : kNaN;
    s.total[i] = variance > 0 ? s.total[i] / variance : kNaN;
  }
  return s;
}

}  // namespace

std::size_t pce_terms(std::size_t k, int degree) {
  // C(k + degree, degree), built up so that every partial product is an integer.
  std::size_t c = 1;
  for (int j = 1; j <= degree; ++j) c = c * (k + static_cast<std::size_t>(j)) / static_cast<std::size_t>(j);
  return c;
}

SensitivityMethod parse_sensitivity_method(const std::string& name) {
  if (name == "local") return SensitivityMethod::local;
  if (name == "morris") return SensitivityMethod::morris;
  if (name == "sobol") return SensitivityMethod::sobol;
  if (name == "pce") return SensitivityMethod::pce;
  throw InputError("unknown sensitivity method '" + name + "' (choose local, morris, sobol or pce)");
}

std::string method_name(SensitivityMethod method) {
  switch (method) {
    case SensitivityMethod::local: return "local";
    case SensitivityMethod::morris: return "morris";
    case SensitivityMethod::sobol: return "sobol";
    case SensitivityMethod::pce: return "pce";
  }
  return "?";
}

Design make_design(const std::vector<Factor>& factors, const StudySettings& settings) {
  if (factors.empty()) throw InputError("sensitivity: no factors to vary");
  for (const Factor& f : factors) {
    if (!(std::isfinite(f.lower) && std::isfinite(f.upper) && f.lower < f.upper))
      throw InputError("sensitivity: factor '" + f.name + "': lower " + number_text(f.lower) + " must be below upper " + number_text(f.upper));
    if (settings.method == SensitivityMethod::local && !(f.nominal >= f.lower && f.nominal <= f.upper))
      throw InputError("sensitivity: factor '" + f.name + "': nominal " + number_text(f.nominal) + " is outside [" + number_text(f.lower) +
                       ", " + number_text(f.upper) + "]");
  }
  if (settings.method != SensitivityMethod::local && settings.samples < 2)
    throw InputError("sensitivity: samples " + std::to_string(settings.samples) + " must be at least 2");
  if (settings.method == SensitivityMethod::morris && (settings.levels < 2 || settings.levels % 2 != 0))
    throw InputError("sensitivity: levels " + std::to_string(settings.levels) + " must be even and at least 2");
  if (!(settings.step_fraction > 0 && settings.step_fraction <= 0.5))
    throw InputError("sensitivity: step_fraction " + number_text(settings.step_fraction) + " must be in (0, 0.5]");
  if (settings.method != SensitivityMethod::local && (settings.bootstrap < 0 || !(settings.confidence > 0 && settings.confidence < 1)))
    throw InputError("sensitivity: bootstrap must be >= 0 and confidence in (0, 1)");
  if (settings.method == SensitivityMethod::pce) {
    if (settings.degree < 1 || settings.degree > 12)
      throw InputError("sensitivity: degree " + std::to_string(settings.degree) + " must be between 1 and 12");
    const std::size_t terms = pce_terms(factors.size(), settings.degree);
    if (terms > 20000)
      throw InputError("sensitivity: degree " + std::to_string(settings.degree) + " in " + std::to_string(factors.size()) + " factors has " +
                       std::to_string(terms) + " terms (at most 20000): lower the degree");
    if (static_cast<std::size_t>(settings.samples) <= terms)
      throw InputError("sensitivity: samples " + std::to_string(settings.samples) + " must exceed the expansion's " + std::to_string(terms) +
                       " terms (degree " + std::to_string(settings.degree) + ", " + std::to_string(factors.size()) +
                       " factors); two to three times the terms is usual");
  }

  Design d;
  d.factors = factors;
  d.settings = settings;
  const std::size_t k = factors.size();
  auto physical = [&](const std::vector<double>& u) {
    std::vector<double> x(k);
    for (std::size_t i = 0; i < k; ++i) x[i] = factors[i].lower + u[i] * (factors[i].upper - factors[i].lower);
    return x;
  };
  Rng rng(settings.seed);
  switch (settings.method) {
    case SensitivityMethod::local: {
      std::vector<double> x0(k);
      for (std::size_t i = 0; i < k; ++i) x0[i] = factors[i].nominal;
      d.points.push_back(x0);
      for (std::size_t i = 0; i < k; ++i) {
        const double h = settings.step_fraction * (factors[i].upper - factors[i].lower);
        std::vector<double> lo = x0, hi = x0;
        lo[i] = std::max(factors[i].lower, x0[i] - h);
        hi[i] = std::min(factors[i].upper, x0[i] + h);
        d.points.push_back(lo);
        d.points.push_back(hi);
      }
      break;
    }
    case SensitivityMethod::morris: {
      const int p = settings.levels;
      const double delta = p / (2.0 * (p - 1));
      for (int t = 0; t < settings.samples; ++t) {
        std::vector<double> u(k);
        for (std::size_t i = 0; i < k; ++i) u[i] = static_cast<double>(rng.below(static_cast<std::uint64_t>(p))) / (p - 1);
        std::vector<std::size_t> order(k);
        std::iota(order.begin(), order.end(), 0);
        for (std::size_t i = k; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
        d.points.push_back(physical(u));
        for (std::size_t i : order) {
          u[i] = u[i] + delta <= 1.0 + 1e-12 ? u[i] + delta : u[i] - delta;
          d.points.push_back(physical(u));
        }
      }
      break;
    }
    case SensitivityMethod::sobol: {
      for (int j = 0; j < settings.samples; ++j) {
        std::vector<double> a(k), b(k);
        for (double& v : a) v = rng.uniform();
        for (double& v : b) v = rng.uniform();
        d.points.push_back(physical(a));
        d.points.push_back(physical(b));
        for (std::size_t i = 0; i < k; ++i) {
          std::vector<double> ab = a;
          ab[i] = b[i];
          d.points.push_back(physical(ab));
        }
      }
      break;
    }
    case SensitivityMethod::pce: {
      // Latin hypercube: each factor's range cut into `samples` strata, one point in each, the
      // strata paired across factors by independent random permutations.
      const auto n = static_cast<std::size_t>(settings.samples);
      std::vector<std::vector<double>> u(n, std::vector<double>(k));
      for (std::size_t i = 0; i < k; ++i) {
        std::vector<std::size_t> stratum(n);
        std::iota(stratum.begin(), stratum.end(), 0);
        for (std::size_t j = n; j > 1; --j) std::swap(stratum[j - 1], stratum[rng.below(j)]);
        for (std::size_t j = 0; j < n; ++j) u[j][i] = (static_cast<double>(stratum[j]) + rng.uniform()) / static_cast<double>(n);
      }
      for (const auto& row : u) d.points.push_back(physical(row));
      break;
    }
  }

  // The points' identity. The expansion's degree, the bootstrap and the confidence belong to the
  // analysis: the points are the same for any of them.
  std::string identity = "arthro sensitivity design 1\nmethod=" + method_name(settings.method) + "\nsamples=" +
                         std::to_string(settings.samples) + "\nlevels=" + std::to_string(settings.levels) + "\nstep_fraction=" +
                         number_text(settings.step_fraction) + "\nseed=" + std::to_string(settings.seed) + "\n";
  for (const Factor& f : factors)
    identity += f.name + "=" + number_text(f.lower) + "," + number_text(f.upper) + "," + number_text(f.nominal) + "\n";
  d.hash = sha256_hex(identity);
  return d;
}

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto fail = [&] { throw InputError("--shard '" + text + "': expected i/N with 1 <= i <= N (e.g. 3/10)"); };
  if (slash == std::string::npos) fail();
  Shard s;
  try {
    std::size_t used_i = 0, used_n = 0;
    s.index = std::stoi(text.substr(0, slash), &used_i);
    s.count = std::stoi(text.substr(slash + 1), &used_n);
    if (used_i != slash || used_n != text.size() - slash - 1) fail();
  } catch (const std::logic_error&) {
    fail();
  }
  if (s.count < 1 || s.index < 1 || s.index > s.count) fail();
  return s;
}

std::vector<std::size_t> shard_points(std::size_t n, const Shard& shard) {
  std::vector<std::size_t> out;
  for (std::size_t i = static_cast<std::size_t>(shard.index - 1); i < n; i += static_cast<std::size_t>(shard.count)) out.push_back(i);
  return out;
}

SensitivityResult analyse(const Design& d, const Evaluations& ev) {
  const std::size_t k = d.factors.size();
  const std::size_t m = ev.outputs.size();
  if (ev.y.size() != d.points.size())
    throw InputError("sensitivity: " + std::to_string(ev.y.size()) + " evaluations for a design of " + std::to_string(d.points.size()) + " points");
  for (std::size_t p = 0; p < ev.y.size(); ++p)
    if (ev.y[p].size() != m) throw InputError("sensitivity: point " + std::to_string(p) + " has " + std::to_string(ev.y[p].size()) + " outputs, expected " + std::to_string(m));

  SensitivityResult r;
  r.method = d.settings.method;
  std::vector<bool> ok(ev.y.size());
  for (std::size_t p = 0; p < ev.y.size(); ++p) {
    ok[p] = finite_row(ev.y[p]);
    if (!ok[p]) ++r.failed_points;
  }
  const std::size_t group = points_per_group(d);
  auto effect = [&](std::size_t o, std::size_t i) -> FactorEffect& { return r.effects[o * k + i]; };
  r.effects.resize(m * k);
  for (std::size_t o = 0; o < m; ++o)
    for (std::size_t i = 0; i < k; ++i) {
      effect(o, i).factor = d.factors[i].name;
      effect(o, i).output = ev.outputs[o];
    }

  switch (d.settings.method) {
    case SensitivityMethod::local: {
      if (!ok[0]) throw ProcessError("sensitivity: the evaluation at the nominal point failed: no local sensitivities");
      r.nominal_output = ev.y[0];
      for (std::size_t i = 0; i < k; ++i) {
        const std::size_t lo = 1 + 2 * i, hi = lo + 1;
        const double dx = d.points[hi][i] - d.points[lo][i];
        for (std::size_t o = 0; o < m; ++o) {
          FactorEffect& e = effect(o, i);
          if (!ok[lo] || !ok[hi] || !(dx > 0)) {
            e.derivative = e.elasticity = e.range_effect = kNaN;
            continue;
          }
          e.derivative = (ev.y[hi][o] - ev.y[lo][o]) / dx;
          e.range_effect = e.derivative * (d.factors[i].upper - d.factors[i].lower);
          const double x0 = d.factors[i].nominal, y0 = ev.y[0][o];
          e.elasticity = (x0 != 0 && y0 != 0) ? e.derivative * x0 / y0 : kNaN;
        }
      }
      break;
    }
    case SensitivityMethod::morris: {
      std::vector<std::vector<std::vector<double>>> ee(m, std::vector<std::vector<double>>(k));
      for (std::size_t t = 0; t * group < d.points.size(); ++t) {
        const std::size_t base = t * group;
        bool all = true;
        for (std::size_t s = 0; s < group; ++s) all = all && ok[base + s];
        if (!all) continue;
        ++r.samples_used;
        for (std::size_t s = 1; s < group; ++s) {
          const std::vector<double>& x_prev = d.points[base + s - 1];
          const std::vector<double>& x = d.points[base + s];
          std::size_t i = 0;
          while (i < k && x[i] == x_prev[i]) ++i;
          if (i == k) continue;
          const double step = (x[i] - x_prev[i]) / (d.factors[i].upper - d.factors[i].lower);
          for (std::size_t o = 0; o < m; ++o) ee[o][i].push_back((ev.y[base + s][o] - ev.y[base + s - 1][o]) / step);
        }
      }
      if (r.samples_used == 0) throw ProcessError("sensitivity: every Morris trajectory has a failed evaluation (each failure's reason is in the log; narrow the factors' ranges)");
      // μ*'s interval: the mean absolute effect over resamples (with replacement) of the
      // factor's effects, one per complete trajectory, so the trajectories stay independent.
      Rng rng(d.settings.seed ^ 0x5b0b0075ull);
      const double tail = (1.0 - d.settings.confidence) / 2.0;
      for (std::size_t o = 0; o < m; ++o)
        for (std::size_t i = 0; i < k; ++i) {
          FactorEffect& e = effect(o, i);
          const std::vector<double>& v = ee[o][i];
          e.effects = static_cast<int>(v.size());
          e.mu = mean(v);
          double abs_sum = 0, sq = 0;
          for (double x : v) abs_sum += std::abs(x);
          e.mu_star = v.empty() ? kNaN : abs_sum / static_cast<double>(v.size());
          for (double x : v) sq += (x - e.mu) * (x - e.mu);
          e.sigma = v.size() > 1 ? std::sqrt(sq / static_cast<double>(v.size() - 1)) : kNaN;
          std::vector<double> resampled;
          for (int b = 0; b < d.settings.bootstrap && !v.empty(); ++b) {
            double sum = 0;
            for (std::size_t j = 0; j < v.size(); ++j) sum += std::abs(v[rng.below(v.size())]);
            resampled.push_back(sum / static_cast<double>(v.size()));
          }
          e.mu_star_low = percentile(resampled, tail);
          e.mu_star_high = percentile(resampled, 1.0 - tail);
        }
      break;
    }
    case SensitivityMethod::sobol: {
      const std::size_t n = d.points.size() / group;
      std::vector<std::size_t> rows;
      for (std::size_t j = 0; j < n; ++j) {
        bool all = true;
        for (std::size_t s = 0; s < group; ++s) all = all && ok[j * group + s];
        if (all) rows.push_back(j);
      }
      r.samples_used = static_cast<int>(rows.size());
      if (rows.size() < 2) throw ProcessError("sensitivity: fewer than 2 Sobol base samples without a failed evaluation (each failure's reason is in the log; narrow the factors' ranges)");
      Rng rng(d.settings.seed ^ 0x5b0b0075ull);
      const double tail = (1.0 - d.settings.confidence) / 2.0;
      r.output_variance.assign(m, kNaN);
      for (std::size_t o = 0; o < m; ++o) {
        std::vector<double> ya(n), yb(n);
        std::vector<std::vector<double>> yab(k, std::vector<double>(n));
        for (std::size_t j : rows) {
          ya[j] = ev.y[j * group][o];
          yb[j] = ev.y[j * group + 1][o];
          for (std::size_t i = 0; i < k; ++i) yab[i][j] = ev.y[j * group + 2 + i][o];
        }
        double sum = 0, sum2 = 0;
        for (std::size_t j : rows) {
          sum += ya[j] + yb[j];
          sum2 += ya[j] * ya[j] + yb[j] * yb[j];
        }
        const double n2 = 2.0 * static_cast<double>(rows.size());
        r.output_variance[o] = sum2 / n2 - (sum / n2) * (sum / n2);
        const SobolSums full = sobol_indices(ya, yb, yab, rows);
        std::vector<std::vector<double>> first_bs(k), total_bs(k);
        std::vector<std::size_t> resample(rows.size());
        for (int b = 0; b < d.settings.bootstrap; ++b) {
          for (std::size_t& j : resample) j = rows[rng.below(rows.size())];
          const SobolSums s = sobol_indices(ya, yb, yab, resample);
          for (std::size_t i = 0; i < k; ++i) {
            if (std::isfinite(s.first[i])) first_bs[i].push_back(s.first[i]);
            if (std::isfinite(s.total[i])) total_bs[i].push_back(s.total[i]);
          }
        }
        for (std::size_t i = 0; i < k; ++i) set_indices(effect(o, i), full, i, first_bs[i], total_bs[i], tail);
      }
      break;
    }
    case SensitivityMethod::pce: {
      std::vector<std::size_t> rows;
      for (std::size_t p = 0; p < ev.y.size(); ++p)
        if (ok[p]) rows.push_back(p);
      const auto alpha = multi_indices(k, d.settings.degree);
      const std::size_t terms = alpha.size();
      r.terms = static_cast<int>(terms);
      r.samples_used = static_cast<int>(rows.size());
      if (rows.size() <= terms)
        throw ProcessError("sensitivity: " + std::to_string(rows.size()) + " points without a failed evaluation for an expansion of " +
                           std::to_string(terms) + " terms (each failure's reason is in the log; add samples or lower the degree)");
      auto outputs_of = [&](const std::vector<std::size_t>& at) {
        Eigen::MatrixXd y(static_cast<Eigen::Index>(at.size()), static_cast<Eigen::Index>(m));
        for (std::size_t j = 0; j < at.size(); ++j)
          for (std::size_t o = 0; o < m; ++o) y(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(o)) = ev.y[at[j]][o];
        return y;
      };
      const Eigen::MatrixXd psi = pce_basis(d, rows, alpha);
      const Eigen::MatrixXd y = outputs_of(rows);
      const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(psi);
      if (qr.rank() < static_cast<Eigen::Index>(terms))
        throw ProcessError("sensitivity: the " + std::to_string(rows.size()) + " points do not determine the expansion's " + std::to_string(terms) +
                           " terms (rank " + std::to_string(qr.rank()) + "): add samples or lower the degree");
      const Eigen::MatrixXd c = qr.solve(y);
      // Leave-one-out residuals of least squares in closed form: e_i / (1 − h_i), h_i the
      // leverage of point i (the squared norm of its row of the thin Q).
      const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(psi.rows(), psi.cols());
      const Eigen::MatrixXd residual = y - psi * c;
      r.loo_q2.assign(m, kNaN);
      r.output_variance.assign(m, kNaN);
      r.output_mean.assign(m, kNaN);
      for (std::size_t o = 0; o < m; ++o) {
        const auto oi = static_cast<Eigen::Index>(o);
        r.output_mean[o] = c(0, oi);
        r.output_variance[o] = c.col(oi).tail(c.rows() - 1).squaredNorm();
        const double y_mean = y.col(oi).mean();
        const double y_variance = (y.col(oi).array() - y_mean).square().mean();
        double loo = 0;
        bool defined = y_variance > 0;
        for (Eigen::Index j = 0; j < psi.rows() && defined; ++j) {
          const double h = q.row(j).squaredNorm();
          if (!(h < 1.0 - 1e-10)) defined = false;
          const double e = residual(j, oi) / (1.0 - h);
          loo += e * e;
        }
        if (defined) r.loo_q2[o] = 1.0 - loo / static_cast<double>(psi.rows()) / y_variance;
      }
      Rng rng(d.settings.seed ^ 0x5b0b0075ull);
      const double tail = (1.0 - d.settings.confidence) / 2.0;
      std::vector<std::vector<std::vector<double>>> first_bs(m, std::vector<std::vector<double>>(k)), total_bs = first_bs;
      std::vector<std::size_t> picked(rows.size()), resample(rows.size());
      for (int b = 0; b < d.settings.bootstrap; ++b) {
        for (std::size_t j = 0; j < rows.size(); ++j) picked[j] = rng.below(rows.size());
        for (std::size_t j = 0; j < rows.size(); ++j) resample[j] = rows[picked[j]];
        Eigen::MatrixXd psi_b(psi.rows(), psi.cols());
        for (std::size_t j = 0; j < rows.size(); ++j) psi_b.row(static_cast<Eigen::Index>(j)) = psi.row(static_cast<Eigen::Index>(picked[j]));
        const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr_b(psi_b);
        if (qr_b.rank() < static_cast<Eigen::Index>(terms)) {
          ++r.bootstrap_rank_deficient;
          continue;
        }
        const Eigen::MatrixXd c_b = qr_b.solve(outputs_of(resample));
        for (std::size_t o = 0; o < m; ++o) {
          const SobolSums s = pce_indices(c_b.col(static_cast<Eigen::Index>(o)), alpha);
          for (std::size_t i = 0; i < k; ++i) {
            if (std::isfinite(s.first[i])) first_bs[o][i].push_back(s.first[i]);
            if (std::isfinite(s.total[i])) total_bs[o][i].push_back(s.total[i]);
          }
        }
      }
      for (std::size_t o = 0; o < m; ++o) {
        const SobolSums full = pce_indices(c.col(static_cast<Eigen::Index>(o)), alpha);
        for (std::size_t i = 0; i < k; ++i) set_indices(effect(o, i), full, i, first_bs[o][i], total_bs[o][i], tail);
      }
      break;
    }
  }
  return r;
}

double ishigami(const std::vector<double>& x, double a, double b) {
  return std::sin(x[0]) + a * std::sin(x[1]) * std::sin(x[1]) + b * std::pow(x[2], 4) * std::sin(x[0]);
}

ExactIndices ishigami_indices(double a, double b) {
  const double pi4 = std::pow(M_PI, 4), pi8 = pi4 * pi4;
  const double v1 = 0.5 * (1 + b * pi4 / 5) * (1 + b * pi4 / 5);
  const double v2 = a * a / 8;
  const double v13 = b * b * pi8 * (1.0 / 18 - 1.0 / 50);
  const double v = v1 + v2 + v13;
  return {{v1 / v, v2 / v, 0.0}, {(v1 + v13) / v, v2 / v, v13 / v}};
}

}  // namespace arthro::optimize
