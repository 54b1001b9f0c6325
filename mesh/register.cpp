#include "mesh/register.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <unordered_map>

#include "common/error.h"
#include "common/parallel.h"
#include "mesh/internal/knn.h"
#include "mesh/normals.h"
#include "mesh/signed_distance.h"

namespace arthro::mesh {

namespace {

// A surface's points for the fit: vertices, each standing for a third of its faces' area, in
// spatial order; every k-th of them when there are more than `max` (the skipped ones' area
// given to the kept).
struct Samples {
  std::vector<Eigen::Index> vertex;
  std::vector<double> weight;
};

Eigen::MatrixX3d in_own_frame(const TriMesh& m, const std::vector<double>& area);

Samples samples_of(const TriMesh& m, int max) {
  const std::vector<double> area = vertex_areas(m);
  // Spatial order in the surface's own principal frame, so that which vertices are kept does not
  // depend on where the surface is or how it is turned.
  const std::vector<std::uint32_t> order = internal::spatial_order(in_own_frame(m, area));
  const std::size_t stride = std::max<std::size_t>(1, (order.size() + static_cast<std::size_t>(max) - 1) / static_cast<std::size_t>(max));
  Samples s;
  for (std::size_t i = 0; i < order.size(); i += stride) {
    double w = 0.0;
    for (std::size_t j = i; j < std::min(order.size(), i + stride); ++j) w += area[order[j]];
    if (area[order[i]] <= 0.0) continue;  // an unreferenced vertex
    s.vertex.push_back(order[i]);
    s.weight.push_back(w);
  }
  return s;
}

// Pairs for one fit: the stage's input point x (what the stage maps), its target y, a weight.
struct Rows {
  std::vector<Eigen::Vector3d> x, y;
  std::vector<Eigen::Vector3d> n;  // the surface's unit normal at the pair (the point-to-plane fits)
  std::vector<double> w;
  double weight_sum() const {
    double s = 0.0;
    for (double v : w) s += v;
    return s;
  }
};

Eigen::Vector3d face_normal(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, Eigen::Index f) {
  const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double len = n.norm();
  return len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

// The closest-point pairs of both directions for the current map: template sample i (input
// X_in[i], now at X_now[i]) to its nearest patient surface point; each patient sample to its
// nearest point of the current template surface, whose input is interpolated over that face.
// Returns the weighted RMS distance of all pairs.
double correspond(const TriMesh& tmpl, const Eigen::MatrixX3d& X_in, const Eigen::MatrixX3d& X_now, const Samples& ts, const TriMesh& patient,
                  const SignedDistance& patient_surface, const Samples& ps, bool both, Rows& rows) {
  const std::size_t nt = ts.vertex.size(), np = both ? ps.vertex.size() : 0;
  rows.x.assign(nt + np, Eigen::Vector3d::Zero());
  rows.y.assign(nt + np, Eigen::Vector3d::Zero());
  rows.w.assign(nt + np, 0.0);
  rows.n.assign(nt + np, Eigen::Vector3d::Zero());
  std::vector<double> d2(nt + np, 0.0);
  parallel_for(nt, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Index v = ts.vertex[i];
      const Eigen::Vector3d now = X_now.row(v).transpose();
      rows.x[i] = X_in.row(v).transpose();
      const SignedDistance::Nearest q = patient_surface.nearest(now);
      rows.y[i] = q.point;
      rows.n[i] = face_normal(patient.V, patient.F, q.face);
      rows.w[i] = ts.weight[i];
      d2[i] = (rows.y[i] - now).squaredNorm();
    }
  });
  if (both) {
    TriMesh now_mesh{X_now, tmpl.F};
    const SignedDistance now_surface(now_mesh);
    parallel_for(np, [&](std::size_t begin, std::size_t end) {
      for (std::size_t j = begin; j < end; ++j) {
        const Eigen::Vector3d p = patient.V.row(ps.vertex[j]).transpose();
        const SignedDistance::Nearest q = now_surface.nearest(p);
        // Barycentric coordinates of q on its face (the current positions), to interpolate the input.
        const Eigen::Vector3d a = X_now.row(tmpl.F(q.face, 0)), b = X_now.row(tmpl.F(q.face, 1)), c = X_now.row(tmpl.F(q.face, 2));
        const Eigen::Vector3d e0 = b - a, e1 = c - a, e2 = q.point - a;
        const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1), d20 = e2.dot(e0), d21 = e2.dot(e1);
        const double den = d00 * d11 - d01 * d01;
        double u = 1.0 / 3.0, v = 1.0 / 3.0;
        if (den > 0.0) {
          v = (d11 * d20 - d01 * d21) / den;
          u = (d00 * d21 - d01 * d20) / den;
        }
        const double t = 1.0 - u - v;
        rows.x[nt + j] = t * X_in.row(tmpl.F(q.face, 0)).transpose() + v * X_in.row(tmpl.F(q.face, 1)).transpose() + u * X_in.row(tmpl.F(q.face, 2)).transpose();
        rows.y[nt + j] = p;
        rows.n[nt + j] = face_normal(X_now, tmpl.F, q.face);
        rows.w[nt + j] = ps.weight[j];
        d2[nt + j] = (p - q.point).squaredNorm();
      }
    });
  }
  double sum = 0.0, weight = 0.0;
  for (std::size_t r = 0; r < d2.size(); ++r) {
    sum += rows.w[r] * d2[r];
    weight += rows.w[r];
  }
  return std::sqrt(sum / weight);
}

struct Similarity {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  double s = 1.0;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return s * (R * x) + t; }
};

// The weighted least-squares similarity (Umeyama 1991) taking the rows' x to their y; with
// `fixed_scale` > 0 a rigid motion at that scale.
Similarity fit_similarity(const Rows& rows, double fixed_scale = 0.0) {
  const double W = rows.weight_sum();
  Eigen::Vector3d mx = Eigen::Vector3d::Zero(), my = Eigen::Vector3d::Zero();
  for (std::size_t r = 0; r < rows.w.size(); ++r) {
    mx += rows.w[r] * rows.x[r];
    my += rows.w[r] * rows.y[r];
  }
  mx /= W;
  my /= W;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  double var_x = 0.0;
  for (std::size_t r = 0; r < rows.w.size(); ++r) {
    const Eigen::Vector3d dx = rows.x[r] - mx, dy = rows.y[r] - my;
    C += rows.w[r] * dy * dx.transpose();
    var_x += rows.w[r] * dx.squaredNorm();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1.0;
  Similarity out;
  out.R = svd.matrixU() * S * svd.matrixV().transpose();
  out.s = fixed_scale > 0.0 ? fixed_scale : (svd.singularValues().asDiagonal() * S).trace() / var_x;
  out.t = my - out.s * out.R * mx;
  return out;
}

// How many monomials of degree 2 to `degree` there are in three variables (0, 6 or 16), and
// the degree whose count that is.
int monomial_count(int degree) { return degree >= 3 ? 16 : (degree == 2 ? 6 : 0); }
int degree_of(Eigen::Index monomials) { return monomials == 16 ? 3 : (monomials == 6 ? 2 : 1); }

// The monomials of degree 2 (x^2, y^2, z^2, xy, yz, zx) and, for degree 3, of degree 3 too.
Eigen::VectorXd monomials(const Eigen::Vector3d& u, int degree) {
  Eigen::VectorXd m(monomial_count(degree));
  if (degree < 2) return m;
  const double x = u.x(), y = u.y(), z = u.z();
  m.head<6>() << x * x, y * y, z * z, x * y, y * z, z * x;
  if (degree >= 3) m.tail<10>() << x * x * x, y * y * y, z * z * z, x * x * y, x * x * z, y * y * x, y * y * z, z * z * x, z * z * y, x * y * z;
  return m;
}

// The weighted least-squares polynomial map (affine, and for `degree` 2 or 3 the higher terms of
// (x - centre) / size) taking the rows' x to their y: point to plane (the distance along the
// surface's normal, which lets the surfaces slide into place in a few iterations where point
// to point creeps), with a point-to-point term of weight kPointWeight that keeps the sliding
// directions determined.
void fit_polynomial(const Rows& rows, Registration& reg, int degree) {
  constexpr double kPointWeight = 0.01;
  const int higher = monomial_count(degree), m = 4 + higher;
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(3 * m, 3 * m);
  Eigen::VectorXd B = Eigen::VectorXd::Zero(3 * m);
  Eigen::VectorXd h(m), a(3 * m);
  for (std::size_t r = 0; r < rows.w.size(); ++r) {
    h.head<3>() = rows.x[r];
    h[3] = 1.0;
    if (higher > 0) h.tail(higher) = monomials((rows.x[r] - reg.quadratic_centre) / reg.quadratic_size, degree);
    // f(x) = Theta h with Theta 3 x m, unknowns column by column: n . f(x) = (h kron n) . vec(Theta).
    for (int c = 0; c < m; ++c) a.segment<3>(3 * c) = h[c] * rows.n[r];
    N.selfadjointView<Eigen::Lower>().rankUpdate(a, rows.w[r]);
    B += rows.w[r] * rows.n[r].dot(rows.y[r]) * a;
    for (int k = 0; k < 3; ++k) {
      a.setZero();
      for (int c = 0; c < m; ++c) a[3 * c + k] = h[c];
      N.selfadjointView<Eigen::Lower>().rankUpdate(a, kPointWeight * rows.w[r]);
      B += kPointWeight * rows.w[r] * rows.y[r][k] * a;
    }
  }
  const Eigen::VectorXd theta = N.selfadjointView<Eigen::Lower>().ldlt().solve(B);
  for (int c = 0; c < 3; ++c) reg.linear.col(c) = theta.segment<3>(3 * c);
  reg.offset = theta.segment<3>(9);
  reg.quadratic.resize(3, higher);
  for (int c = 0; c < higher; ++c) reg.quadratic.col(c) = theta.segment<3>(12 + 3 * c);
}

// Control points of a field: the samples' inputs thinned to one per cell of the given size (the
// first in spatial order).
std::vector<Eigen::Vector3d> controls_in_cells(const Eigen::MatrixX3d& X_in, const Samples& ts, double cell) {
  struct Key {
    long long i, j, k;
    bool operator==(const Key& o) const { return i == o.i && j == o.j && k == o.k; }
  };
  struct Hash {
    std::size_t operator()(const Key& k) const { return std::hash<long long>()(k.i * 73856093LL ^ k.j * 19349663LL ^ k.k * 83492791LL); }
  };
  std::unordered_map<Key, int, Hash> taken;
  std::vector<Eigen::Vector3d> c;
  for (Eigen::Index v : ts.vertex) {
    const Eigen::Vector3d x = X_in.row(v).transpose();
    const Key key{static_cast<long long>(std::floor(x.x() / cell)), static_cast<long long>(std::floor(x.y() / cell)),
                  static_cast<long long>(std::floor(x.z() / cell))};
    if (taken.emplace(key, 0).second) c.push_back(x);
  }
  return c;
}

// At most `max_controls` of them: the cells grown where half a width would give more (the
// field's fit costs the square of their number).
std::vector<Eigen::Vector3d> controls_of(const Eigen::MatrixX3d& X_in, const Samples& ts, double width, int max_controls) {
  for (double cell = 0.5 * width;; cell *= 1.2) {
    std::vector<Eigen::Vector3d> c = controls_in_cells(X_in, ts, cell);
    if (static_cast<int>(c.size()) <= max_controls) return c;
  }
}

// The field stage's weights for the rows: argmin sum w |x + Phi W - y|^2 + lambda tr(W' G W).
void fit_field(const Rows& rows, DeformationStage& stage, double smoothness) {
  const std::size_t K = stage.centres.size(), N = rows.w.size();
  const double inv = -0.5 / (stage.width_m * stage.width_m);
  Eigen::MatrixXd Phi(static_cast<Eigen::Index>(N), static_cast<Eigen::Index>(K));
  Eigen::MatrixX3d R(static_cast<Eigen::Index>(N), 3);
  parallel_for(N, [&](std::size_t begin, std::size_t end) {
    for (std::size_t r = begin; r < end; ++r) {
      const double sw = std::sqrt(rows.w[r]);
      for (std::size_t k = 0; k < K; ++k)
        Phi(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(k)) = sw * std::exp(inv * (rows.x[r] - stage.centres[k]).squaredNorm());
      R.row(static_cast<Eigen::Index>(r)) = sw * (rows.y[r] - rows.x[r]).transpose();
    }
  });
  Eigen::MatrixXd G(static_cast<Eigen::Index>(K), static_cast<Eigen::Index>(K));
  for (std::size_t a = 0; a < K; ++a)
    for (std::size_t b = 0; b < K; ++b) G(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = std::exp(inv * (stage.centres[a] - stage.centres[b]).squaredNorm());
  Eigen::MatrixXd M = Phi.transpose() * Phi;
  M += smoothness * rows.weight_sum() * G;
  const Eigen::MatrixX3d W = M.ldlt().solve(Phi.transpose() * R);
  stage.weights.resize(K);
  for (std::size_t k = 0; k < K; ++k) stage.weights[k] = W.row(static_cast<Eigen::Index>(k)).transpose();
}

struct PrincipalFrame {
  Eigen::Vector3d centre;
  Eigen::Matrix3d axes;  // columns: principal directions, ascending variance, right-handed
  double variance;       // trace of the covariance
};

PrincipalFrame principal_frame(const TriMesh& m) {
  const std::vector<double> area = vertex_areas(m);
  double W = 0.0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (Eigen::Index v = 0; v < m.num_vertices(); ++v) {
    W += area[static_cast<std::size_t>(v)];
    c += area[static_cast<std::size_t>(v)] * m.V.row(v).transpose();
  }
  if (!(W > 0.0)) throw InputError("register: a mesh has no area");
  c /= W;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (Eigen::Index v = 0; v < m.num_vertices(); ++v) {
    const Eigen::Vector3d d = m.V.row(v).transpose() - c;
    C += area[static_cast<std::size_t>(v)] * d * d.transpose();
  }
  C /= W;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  PrincipalFrame f{c, eig.eigenvectors(), C.trace()};
  if (!(eig.eigenvalues()(0) > 1e-12 * C.trace())) throw InputError("register: a mesh is flat (no volume to register)");
  if (f.axes.determinant() < 0) f.axes.col(0) *= -1.0;
  return f;
}

// The vertices in the surface's principal frame: centred on its area centroid, along its
// principal axes, each of the two longest signed so that the third moment along it is positive
// (the third their cross product).
Eigen::MatrixX3d in_own_frame(const TriMesh& m, const std::vector<double>& area) {
  const PrincipalFrame f = principal_frame(m);
  Eigen::MatrixX3d U = (m.V.rowwise() - f.centre.transpose()) * f.axes;
  Eigen::Matrix3d axes = f.axes;
  for (int k = 1; k < 3; ++k) {
    double third = 0.0;
    for (Eigen::Index v = 0; v < U.rows(); ++v) third += area[static_cast<std::size_t>(v)] * std::pow(U(v, k), 3);
    if (third < 0) axes.col(k) *= -1.0;
  }
  axes.col(0) = axes.col(1).cross(axes.col(2));
  return (m.V.rowwise() - f.centre.transpose()) * axes;
}

void check_mesh(const TriMesh& m, const char* which) {
  if (m.num_vertices() < 4 || m.num_faces() < 4) throw InputError(std::string("register: the ") + which + " mesh has fewer than 4 vertices or faces");
  if (!m.V.allFinite()) throw InputError(std::string("register: the ") + which + " mesh has a non-finite vertex");
}

Eigen::MatrixX3d mapped(const Eigen::MatrixX3d& X, const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& f) {
  Eigen::MatrixX3d Y(X.rows(), 3);
  parallel_for(static_cast<std::size_t>(X.rows()), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) Y.row(static_cast<Eigen::Index>(i)) = f(X.row(static_cast<Eigen::Index>(i)).transpose()).transpose();
  });
  return Y;
}

// What every stage after the starts repeats: pair the surfaces (both ways) as `map` carries
// the stage's input positions of the template's vertices, fit the stage to the pairs, until the
// RMS distance changes by less than the tolerance or `max` iterations. Returns the last RMS
// distance (of the pairs the last fit was not made from, when it stopped on the tolerance).
struct Stages {
  const TriMesh& from;
  const TriMesh& to;
  const SignedDistance& to_surface;
  const Samples &ts, &ps;
  double tolerance;
  int& iterations;
  Rows rows;

  template <class Map, class Fit>
  double run(const Eigen::MatrixX3d& input, int max, const Map& map, const Fit& fit) {
    double last = std::numeric_limits<double>::infinity(), rms = last;
    for (int it = 0; it < max; ++it, ++iterations) {
      rms = correspond(from, input, mapped(input, map), ts, to, to_surface, ps, true, rows);
      if (std::abs(last - rms) <= tolerance * rms) break;
      last = rms;
      fit(rows);
    }
    return rms;
  }
};

// The start and the similarity stage; returns the weighted RMS distance at its end.
struct SimilarityFit {
  Similarity sim;
  double rms = 0.0;
  int iterations = 0;
};

SimilarityFit fit_similarity_stage(const TriMesh& from, const TriMesh& to, const SignedDistance& to_surface, const Samples& ts, const Samples& ps,
                                   const RegistrationOptions& o) {
  const PrincipalFrame pf = principal_frame(from), pt = principal_frame(to);
  const double s0 = std::sqrt(pt.variance / pf.variance);
  // A coarse subset for the starts: rigid at the variance's scale, template to patient only.
  Samples coarse;
  const std::size_t stride = std::max<std::size_t>(1, ts.vertex.size() / 300);
  for (std::size_t i = 0; i < ts.vertex.size(); i += stride) {
    coarse.vertex.push_back(ts.vertex[i]);
    coarse.weight.push_back(ts.weight[i]);
  }
  SimilarityFit best;
  best.rms = std::numeric_limits<double>::infinity();
  Rows rows;
  int iterations = 0;
  for (int flip = 0; flip < 2; ++flip)
    for (int turn = 0; turn < 12; ++turn) {
      const Eigen::Matrix3d Q = Eigen::AngleAxisd(M_PI * flip, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                                Eigen::AngleAxisd(2.0 * M_PI * turn / 12.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      Similarity sim;
      sim.R = pt.axes * Q * pf.axes.transpose();
      sim.s = s0;
      sim.t = pt.centre - s0 * sim.R * pf.centre;
      double rms = 0.0;
      for (int it = 0; it < 8; ++it, ++iterations) {
        const Eigen::MatrixX3d now = mapped(from.V, [&](const Eigen::Vector3d& x) { return sim.apply(x); });
        rms = correspond(from, from.V, now, coarse, to, to_surface, ps, false, rows);
        sim = fit_similarity(rows, s0);
      }
      if (rms < best.rms) {
        best.sim = sim;
        best.rms = rms;
      }
    }
  // The similarity stage from the best start, both directions, scale free.
  Stages stages{from, to, to_surface, ts, ps, o.tolerance, iterations, {}};
  best.rms = stages.run(from.V, o.similarity_iterations, [&](const Eigen::Vector3d& x) { return best.sim.apply(x); },
                        [&](const Rows& pairs) { best.sim = fit_similarity(pairs); });
  best.iterations = iterations;
  return best;
}

double percentile95(std::vector<double> d) {
  if (d.empty()) return 0.0;
  std::sort(d.begin(), d.end());
  return d[std::min(d.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(d.size()))) - 1)];
}

SurfaceResiduals residuals(const Eigen::MatrixX3d& points, const SignedDistance& surface) {
  std::vector<double> d(static_cast<std::size_t>(points.rows()));
  parallel_for(d.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Vector3d p = points.row(static_cast<Eigen::Index>(i)).transpose();
      d[i] = (surface.nearest(p).point - p).norm();
    }
  });
  SurfaceResiduals r;
  for (double v : d) {
    r.mean_m += v;
    r.max_m = std::max(r.max_m, v);
  }
  r.mean_m /= static_cast<double>(std::max<std::size_t>(1, d.size()));
  r.p95_m = percentile95(d);
  return r;
}

// The smallest determinant of the map's Jacobian (central differences of step h) over the points.
double min_jacobian(const Eigen::MatrixX3d& points, const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& map, double h) {
  std::vector<double> dets(static_cast<std::size_t>(points.rows()), 1.0);
  parallel_for(dets.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Vector3d x = points.row(static_cast<Eigen::Index>(i)).transpose();
      Eigen::Matrix3d J;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
        J.col(k) = (map(x + e) - map(x - e)) / (2.0 * h);
      }
      dets[i] = J.determinant();
    }
  });
  return dets.empty() ? 1.0 : *std::min_element(dets.begin(), dets.end());
}

// A field stage may shrink the surface locally, not nearly crush or fold it.
constexpr double kMinStageJacobian = 0.2;

}  // namespace

Eigen::Vector3d DeformationStage::apply(const Eigen::Vector3d& x) const {
  const double inv = -0.5 / (width_m * width_m);
  Eigen::Vector3d y = x;
  for (std::size_t k = 0; k < centres.size(); ++k) {
    const double r2 = (x - centres[k]).squaredNorm();
    if (r2 < 49.0 * width_m * width_m) y += std::exp(inv * r2) * weights[k];  // beyond 7 widths: below 3e-11
  }
  return y;
}

Eigen::Vector3d Registration::polynomial(const Eigen::Vector3d& x) const {
  if (quadratic.cols() == 0) return linear * x + offset;
  return linear * x + offset + quadratic * monomials((x - quadratic_centre) / quadratic_size, polynomial_degree());
}

int Registration::polynomial_degree() const { return degree_of(quadratic.cols()); }

Eigen::Vector3d Registration::operator()(const Eigen::Vector3d& x) const {
  Eigen::Vector3d y = polynomial(x);
  for (const DeformationStage& s : field) y = s.apply(y);
  return y;
}

Eigen::Isometry3d Registration::rigid() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation;
  X.translation() = translation;
  return X;
}

double Registration::p95_m() const { return std::max(template_to_patient.p95_m, patient_to_template.p95_m); }
double Registration::max_m() const { return std::max(template_to_patient.max_m, patient_to_template.max_m); }

Eigen::Isometry3d fit_rigid(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
  if (from.size() != to.size() || from.size() < 3) throw InputError("fit_rigid: needs at least three pairs of points, got " + std::to_string(std::min(from.size(), to.size())));
  Rows rows;
  rows.x = from;
  rows.y = to;
  rows.w.assign(from.size(), 1.0);
  const Similarity s = fit_similarity(rows, 1.0);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = s.R;
  X.translation() = s.t;
  return X;
}

namespace {

// What every stage reads: the patient's surface and both surfaces' samples.
struct Surfaces {
  SignedDistance to_surface;
  Samples ts, ps;
  Surfaces(const TriMesh& from, const TriMesh& to, const RegistrationOptions& o)
      : to_surface(to), ts(samples_of(from, o.max_samples)), ps(samples_of(to, o.max_samples)) {}
};

// The start, the similarity stage and the affine stage (no residuals).
Registration affine_stages(const TriMesh& from, const TriMesh& to, const Surfaces& s, const RegistrationOptions& o) {
  const SimilarityFit start = fit_similarity_stage(from, to, s.to_surface, s.ts, s.ps, o);
  Registration reg;
  reg.rotation = start.sim.R;
  reg.scale = start.sim.s;
  reg.translation = start.sim.t;
  reg.similarity_rms_m = start.rms;
  reg.iterations = start.iterations;
  reg.linear = start.sim.s * start.sim.R;
  reg.offset = start.sim.t;
  Stages stages{from, to, s.to_surface, s.ts, s.ps, o.tolerance, reg.iterations, {}};
  stages.run(from.V, o.affine_iterations, [&](const Eigen::Vector3d& x) { return reg.polynomial(x); },
             [&](const Rows& pairs) { fit_polynomial(pairs, reg, 1); });
  reg.axis_scales = Eigen::JacobiSVD<Eigen::Matrix3d>(reg.linear).singularValues();
  return reg;
}

Registration refined_stages(const TriMesh& from, const TriMesh& to, const Surfaces& s, Registration affine, const RegistrationOptions& o);

}  // namespace

Registration register_affine(const TriMesh& from, const TriMesh& to, const RegistrationOptions& o) {
  check_mesh(from, "template");
  check_mesh(to, "patient");
  const Surfaces s(from, to, o);
  Registration reg = affine_stages(from, to, s, o);
  const TriMesh carried{mapped(from.V, [&](const Eigen::Vector3d& x) { return reg.polynomial(x); }), from.F};
  reg.template_to_patient = residuals(carried.V, s.to_surface);
  reg.patient_to_template = residuals(to.V, SignedDistance(carried));
  return reg;
}

Registration register_surface(const TriMesh& from, const TriMesh& to, const RegistrationOptions& o) {
  check_mesh(from, "template");
  check_mesh(to, "patient");
  const Surfaces s(from, to, o);
  return refined_stages(from, to, s, affine_stages(from, to, s, o), o);
}

Registration refine_registration(const TriMesh& from, const TriMesh& to, Registration affine, const RegistrationOptions& o) {
  return refined_stages(from, to, Surfaces(from, to, o), std::move(affine), o);
}

namespace {

// The polynomial stage and the field after `affine`, and the whole map's residuals.
Registration refined_stages(const TriMesh& from, const TriMesh& to, const Surfaces& s, Registration affine, const RegistrationOptions& o) {
  Registration reg = std::move(affine);
  const SignedDistance& to_surface = s.to_surface;
  const Samples &ts = s.ts, &ps = s.ps;
  Stages stages{from, to, to_surface, ts, ps, o.tolerance, reg.iterations, {}};

  // The quadratic stage, in coordinates centred on the template and scaled by its size.
  const Eigen::Vector3d lo = from.V.colwise().minCoeff().transpose(), hi = from.V.colwise().maxCoeff().transpose();
  reg.quadratic_centre = 0.5 * (lo + hi);
  reg.quadratic_size = 0.5 * (hi - lo).norm();
  // A degree that folds the surface (the map's Jacobian determinant below 0.2 of the affine
  // map's somewhere on it) is replaced by the next lower one.
  const Eigen::Matrix3d affine_linear = reg.linear;
  const Eigen::Vector3d affine_offset = reg.offset;
  for (int degree = o.polynomial_degree; degree >= 2; --degree) {
    reg.linear = affine_linear;
    reg.offset = affine_offset;
    reg.quadratic.resize(3, 0);
    stages.run(from.V, o.quadratic_iterations, [&](const Eigen::Vector3d& x) { return reg.polynomial(x); },
               [&](const Rows& pairs) { fit_polynomial(pairs, reg, degree); });
    const double h = 1e-6 * (hi - lo).norm();
    if (min_jacobian(from.V, [&](const Eigen::Vector3d& x) { return reg.polynomial(x); }, h) >= kMinStageJacobian * affine_linear.determinant()) break;
    reg.linear = affine_linear;  // none folds: the affine map alone
    reg.offset = affine_offset;
    reg.quadratic.resize(3, 0);
  }

  // The field, coarse to fine: each stage maps the previous stages' output.
  const double diagonal = (hi - lo).norm() * std::cbrt(std::abs(reg.linear.determinant()));
  Eigen::MatrixX3d input = mapped(from.V, [&](const Eigen::Vector3d& x) { return reg.polynomial(x); });
  for (double fraction : o.widths) {
    // A stage that folds the surface (its Jacobian's determinant near or below zero somewhere)
    // is fitted again ten times smoother, up to three times; then it is left out.
    for (double smoothness = o.smoothness, tries = 0; tries < 4; smoothness *= 10.0, ++tries) {
      DeformationStage stage;
      stage.width_m = fraction * diagonal;
      stage.smoothness = smoothness;
      stage.centres = controls_of(input, ts, stage.width_m, o.max_controls);
      stage.weights.assign(stage.centres.size(), Eigen::Vector3d::Zero());
      stages.run(input, o.field_iterations, [&](const Eigen::Vector3d& x) { return stage.apply(x); },
                 [&](const Rows& pairs) { fit_field(pairs, stage, smoothness); });
      if (min_jacobian(input, [&](const Eigen::Vector3d& x) { return stage.apply(x); }, 1e-3 * stage.width_m) < kMinStageJacobian) continue;
      input = mapped(input, [&](const Eigen::Vector3d& x) { return stage.apply(x); });
      reg.field.push_back(std::move(stage));
      break;
    }
  }

  // How well it fits, over every vertex of both surfaces, and whether the field folds.
  const TriMesh carried{input, from.F};
  reg.template_to_patient = residuals(carried.V, to_surface);
  reg.patient_to_template = residuals(to.V, SignedDistance(carried));
  reg.min_jacobian = min_jacobian(from.V, reg, 1e-6 * (hi - lo).norm()) / reg.linear.determinant();
  return reg;
}

}  // namespace

}  // namespace arthro::mesh
