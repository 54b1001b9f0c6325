#include "sim/distance_field.h"

#include <cmath>
#include <limits>
#include <string>

#include "common/error.h"

namespace arthro::sim {

namespace {

// Uniform cubic B-spline basis at t in [0, 1), its first and second derivatives.
void basis(double t, double w[4], double dw[4], double ddw[4]) {
  const double s = 1.0 - t, t2 = t * t, t3 = t2 * t;
  w[0] = s * s * s / 6.0;
  w[1] = (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0;
  w[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0;
  w[3] = t3 / 6.0;
  dw[0] = -0.5 * s * s;
  dw[1] = 1.5 * t2 - 2.0 * t;
  dw[2] = -1.5 * t2 + t + 0.5;
  dw[3] = 0.5 * t2;
  ddw[0] = s;
  ddw[1] = 3.0 * t - 2.0;
  ddw[2] = -3.0 * t + 1.0;
  ddw[3] = t;
}

}  // namespace

DistanceField::DistanceField(std::shared_ptr<const mesh::SignedDistance> surface, double spacing_m, double band_m)
    : surface_(std::move(surface)), spacing_(spacing_m), band_(band_m) {
  if (!(spacing_m > 0) || !std::isfinite(spacing_m)) throw InputError("distance field: spacing must be positive, got " + std::to_string(spacing_m * 1e3) + " mm");
  if (!(band_m > 0) || !std::isfinite(band_m)) throw InputError("distance field: band must be positive, got " + std::to_string(band_m * 1e3) + " mm");
  // The grid covers the mesh's bounds plus the band and the B-spline's reach, in whole bricks.
  const double margin = band_m + 4.0 * spacing_m;
  lo_ = surface_->lower() - Eigen::Vector3d::Constant(margin);
  const Eigen::Vector3d extent = surface_->upper() - surface_->lower() + Eigen::Vector3d::Constant(2.0 * margin);
  for (int a = 0; a < 3; ++a) {
    bricks_[a] = static_cast<int>(std::ceil(extent[a] / spacing_m / kBrick)) + 1;
    nodes_[a] = bricks_[a] * kBrick;
  }
  const double total = static_cast<double>(bricks_[0]) * bricks_[1] * bricks_[2];
  if (total > 5e7) throw InputError("distance field: " + std::to_string(total) + " bricks at spacing " + std::to_string(spacing_m * 1e3) + " mm: use a coarser spacing");
  cache_size_ = static_cast<std::size_t>(total);
  cache_ = std::make_unique<std::atomic<const Brick*>[]>(cache_size_);
  for (std::size_t i = 0; i < cache_size_; ++i) cache_[i].store(nullptr, std::memory_order_relaxed);
}

DistanceField::~DistanceField() {
  for (std::size_t i = 0; i < cache_size_; ++i) delete cache_[i].load(std::memory_order_relaxed);
}

const DistanceField::Brick& DistanceField::brick(int bi, int bj, int bk) const {
  std::atomic<const Brick*>& slot = cache_[static_cast<std::size_t>((static_cast<long>(bk) * bricks_[1] + bj) * bricks_[0] + bi)];
  if (const Brick* known = slot.load(std::memory_order_acquire)) return *known;
  auto b = std::make_unique<Brick>();
  const Eigen::Vector3d origin = lo_ + spacing_ * kBrick * Eigen::Vector3d(bi, bj, bk);
  const Eigen::Vector3d centre = origin + Eigen::Vector3d::Constant(0.5 * spacing_ * (kBrick - 1));
  const double half_diagonal = std::sqrt(3.0) * 0.5 * spacing_ * (kBrick - 1);
  const double c = (*surface_)(centre);
  if (c - half_diagonal > band_) {
    b->far = true;
    b->far_value = c - half_diagonal;
  } else {
    Eigen::MatrixX3d points(kBrick * kBrick * kBrick, 3);
    int n = 0;
    for (int k = 0; k < kBrick; ++k)
      for (int j = 0; j < kBrick; ++j)
        for (int i = 0; i < kBrick; ++i) points.row(n++) = (origin + spacing_ * Eigen::Vector3d(i, j, k)).transpose();
    b->nodes = surface_->values_near(points);
  }
  // Another thread may have stored the same brick meanwhile: keep the first, drop this one.
  const Brick* expected = nullptr;
  if (!slot.compare_exchange_strong(expected, b.get(), std::memory_order_acq_rel, std::memory_order_acquire)) return *expected;
  if (!b->far) computed_.fetch_add(1, std::memory_order_relaxed);
  return *b.release();
}

double DistanceField::lower_bound(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d u = (p - lo_) / spacing_;
  for (int a = 0; a < 3; ++a)
    if (!(u[a] >= 1.0 && u[a] < nodes_[a] - 3.0)) return band_;  // outside the grid: at() says band_ + more
  const Brick& b = brick(static_cast<int>(u[0]) / kBrick, static_cast<int>(u[1]) / kBrick, static_cast<int>(u[2]) / kBrick);
  // Every node of the stencil is within 2 sqrt(3) spacing of p, and the distance is
  // 1-Lipschitz: nodes in this brick's neighbours are above far_value - 3.5 spacing.
  return b.far ? b.far_value - 3.5 * spacing_ : -std::numeric_limits<double>::infinity();
}

DistanceField::Sample DistanceField::at(const Eigen::Vector3d& p, double level) const {
  Sample s;
  const Eigen::Vector3d u = (p - lo_) / spacing_;
  int i0[3];
  double w[3][4], dw[3][4], ddw[3][4];
  for (int a = 0; a < 3; ++a) {
    if (!(u[a] >= 1.0 && u[a] < nodes_[a] - 3.0)) {
      s.value = band_ + (p - lo_).norm();  // outside the grid: far from the surface
      return s;
    }
    i0[a] = static_cast<int>(std::floor(u[a]));
    basis(u[a] - i0[a], w[a], dw[a], ddw[a]);
  }
  const Brick& home = brick(i0[0] / kBrick, i0[1] / kBrick, i0[2] / kBrick);
  if (home.far) {
    s.value = home.far_value;
    return s;
  }
  // The 4 x 4 x 4 stencil's node values, then the separable contraction: along x first.
  // The stencil spans at most two bricks along each axis: look the (up to) eight up once.
  int first[3], sel[3][4], loc[3][4];
  for (int a = 0; a < 3; ++a) {
    first[a] = (i0[a] - 1) / kBrick;
    for (int k = 0; k < 4; ++k) {
      const int i = i0[a] - 1 + k;
      sel[a][k] = i / kBrick - first[a];
      loc[a][k] = i % kBrick;
    }
  }
  const Brick* near[2][2][2];
  for (int c = 0; c < 2; ++c)
    for (int b = 0; b < 2; ++b)
      for (int a = 0; a < 2; ++a) {
        const bool used = (a == 0 || sel[0][3] == 1) && (b == 0 || sel[1][3] == 1) && (c == 0 || sel[2][3] == 1);
        near[c][b][a] = used ? &brick(first[0] + a, first[1] + b, first[2] + c) : nullptr;
      }
  double f[4][4][4];
  for (int c = 0; c < 4; ++c)
    for (int b = 0; b < 4; ++b)
      for (int a = 0; a < 4; ++a) {
        const Brick& br = *near[sel[2][c]][sel[1][b]][sel[0][a]];
        f[c][b][a] = br.far ? br.far_value : br.nodes[static_cast<std::size_t>((loc[2][c] * kBrick + loc[1][b]) * kBrick + loc[0][a])];
      }
  // The value alone first: most queries are of samples that do not touch.
  {
    double v = 0;
    for (int c = 0; c < 4; ++c)
      for (int b = 0; b < 4; ++b) {
        double vx = 0;
        for (int a = 0; a < 4; ++a) vx += w[0][a] * f[c][b][a];
        v += vx * w[1][b] * w[2][c];
      }
    if (v >= level) {
      s.value = v;
      return s;
    }
  }
  double fx[4][4], dfx[4][4], ddfx[4][4];  // [c][b]
  for (int c = 0; c < 4; ++c)
    for (int b = 0; b < 4; ++b) {
      double v0 = 0, v1 = 0, v2 = 0;
      for (int a = 0; a < 4; ++a) {
        v0 += w[0][a] * f[c][b][a];
        v1 += dw[0][a] * f[c][b][a];
        v2 += ddw[0][a] * f[c][b][a];
      }
      fx[c][b] = v0, dfx[c][b] = v1, ddfx[c][b] = v2;
    }
  double v = 0;
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (int c = 0; c < 4; ++c)
    for (int b = 0; b < 4; ++b) {
      const double wbc = w[1][b] * w[2][c], dby = dw[1][b] * w[2][c], dcz = w[1][b] * dw[2][c];
      v += fx[c][b] * wbc;
      g.x() += dfx[c][b] * wbc;
      g.y() += fx[c][b] * dby;
      g.z() += fx[c][b] * dcz;
      h(0, 0) += ddfx[c][b] * wbc;
      h(1, 1) += fx[c][b] * ddw[1][b] * w[2][c];
      h(2, 2) += fx[c][b] * w[1][b] * ddw[2][c];
      h(0, 1) += dfx[c][b] * dby;
      h(0, 2) += dfx[c][b] * dcz;
      h(1, 2) += fx[c][b] * dw[1][b] * dw[2][c];
    }
  h(1, 0) = h(0, 1);
  h(2, 0) = h(0, 2);
  h(2, 1) = h(1, 2);
  s.value = v;
  s.gradient = g / spacing_;
  s.hessian = h / (spacing_ * spacing_);
  return s;
}

}  // namespace arthro::sim
