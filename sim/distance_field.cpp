#include "sim/distance_field.h"

#include <cmath>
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
  cache_.resize(static_cast<std::size_t>(total));
}

const DistanceField::Brick& DistanceField::brick(int bi, int bj, int bk) const {
  auto& slot = cache_[static_cast<std::size_t>((static_cast<long>(bk) * bricks_[1] + bj) * bricks_[0] + bi)];
  if (slot) return *slot;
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
    b->nodes = surface_->values(points);
    ++computed_;
  }
  slot = std::move(b);
  return *slot;
}

double DistanceField::node(int i, int j, int k) const {
  const Brick& b = brick(i / kBrick, j / kBrick, k / kBrick);
  if (b.far) return b.far_value;
  return b.nodes[static_cast<std::size_t>(((k % kBrick) * kBrick + (j % kBrick)) * kBrick + (i % kBrick))];
}

bool DistanceField::far_above(const Eigen::Vector3d& p, double level) const {
  const Eigen::Vector3d u = (p - lo_) / spacing_;
  for (int a = 0; a < 3; ++a)
    if (!(u[a] >= 1.0 && u[a] < nodes_[a] - 3.0)) return true;
  const Brick& b = brick(static_cast<int>(u[0]) / kBrick, static_cast<int>(u[1]) / kBrick, static_cast<int>(u[2]) / kBrick);
  // Every node of the stencil is within 2 sqrt(3) spacing of p, and the distance is
  // 1-Lipschitz: nodes in this brick's neighbours are above far_value - 4 spacing.
  return b.far && b.far_value - 4.0 * spacing_ > level;
}

DistanceField::Sample DistanceField::at(const Eigen::Vector3d& p) const {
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
  double v = 0;
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (int c = 0; c < 4; ++c)
    for (int b = 0; b < 4; ++b) {
      const double wbc = w[1][b] * w[2][c], dby = dw[1][b] * w[2][c], dcz = w[1][b] * dw[2][c];
      const double ddyy = ddw[1][b] * w[2][c], ddzz = w[1][b] * ddw[2][c], ddyz = dw[1][b] * dw[2][c];
      for (int a = 0; a < 4; ++a) {
        const double f = node(i0[0] - 1 + a, i0[1] - 1 + b, i0[2] - 1 + c);
        v += w[0][a] * wbc * f;
        g.x() += dw[0][a] * wbc * f;
        g.y() += w[0][a] * dby * f;
        g.z() += w[0][a] * dcz * f;
        h(0, 0) += ddw[0][a] * wbc * f;
        h(1, 1) += w[0][a] * ddyy * f;
        h(2, 2) += w[0][a] * ddzz * f;
        h(0, 1) += dw[0][a] * dby * f;
        h(0, 2) += dw[0][a] * dcz * f;
        h(1, 2) += w[0][a] * ddyz * f;
      }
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
