#include "sim/analysis.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/error.h"

namespace arthro::sim::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d unit(const Eigen::Vector3d& v, const char* what) {
  const double n = v.norm();
  if (!(n > 1e-9)) throw InputError(std::string("anatomical frame: ") + what + " is degenerate (landmarks coincide or are collinear)");
  return v / n;
}

Eigen::Isometry3d frame(const Eigen::Vector3d& origin, const Eigen::Vector3d& x, const Eigen::Vector3d& y, const Eigen::Vector3d& z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = origin;
  return X;
}

// Minimum-norm change from x_ref solving A x = b, ignoring directions whose singular value is
// below tolerance * largest. Returns the number of directions kept.
int solve_truncated(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& x_ref, double tolerance, Eigen::VectorXd& x) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const Eigen::VectorXd r = svd.matrixU().transpose() * (b - A * x_ref);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(s.size());
  int kept = 0;
  for (Eigen::Index k = 0; k < s.size(); ++k)
    if (s[0] > 0 && s[k] > tolerance * s[0]) {
      y[k] = r[k] / s[k];
      ++kept;
    }
  x = x_ref + svd.matrixV() * y;
  return kept;
}

double rotation_between(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb) { return Eigen::AngleAxisd(Rb * Ra.transpose()).angle(); }

}  // namespace

Eigen::Isometry3d humerus_frame(const Eigen::Vector3d& em, const Eigen::Vector3d& el, const Eigen::Vector3d& head, Side side) {
  const Eigen::Vector3d origin = 0.5 * (em + el);
  const Eigen::Vector3d y = unit(head - origin, "humerus Y (epicondyle midpoint to head centre)");
  const Eigen::Vector3d right = side == Side::right ? Eigen::Vector3d(el - em) : Eigen::Vector3d(em - el);
  const Eigen::Vector3d z = unit(right - right.dot(y) * y, "humerus Z (epicondyle line)");
  return frame(origin, y.cross(z), y, z);
}

Eigen::Isometry3d forearm_frame(const Eigen::Vector3d& us, const Eigen::Vector3d& rs, const Eigen::Vector3d& ec, Side side) {
  const Eigen::Vector3d y = unit(ec - us, "forearm Y (ulnar styloid to elbow centre)");
  const Eigen::Vector3d across = rs - us;
  const Eigen::Vector3d x = unit(side == Side::right ? Eigen::Vector3d((ec - us).cross(across)) : Eigen::Vector3d(across.cross(ec - us)),
                                 "forearm X (plane of the styloids and the elbow centre)");
  return frame(us, x, y, x.cross(y));
}

JointAngles joint_angles(const Eigen::Matrix3d& R, Side side) {
  // R = Rz(a) Rx(b) Ry(c): row 2 is (-cos b sin c, sin b, cos b cos c), column 1 is
  // (-sin a cos b, cos a cos b, sin b).
  JointAngles j;
  const double b = std::asin(std::clamp(R(2, 1), -1.0, 1.0));
  j.flexion = std::atan2(-R(0, 1), R(1, 1));
  const double c = std::atan2(-R(2, 0), R(2, 2));
  // Right arm: +b moves the distal forearm medially (varus); +c turns the anterior face medially
  // (internal). The left arm mirrors both.
  j.valgus = side == Side::right ? -b : b;
  j.internal = side == Side::right ? c : -c;
  return j;
}

Eigen::Matrix3d rotation_from_angles(const JointAngles& j, Side side) {
  const double b = side == Side::right ? -j.valgus : j.valgus;
  const double c = side == Side::right ? j.internal : -j.internal;
  return (Eigen::AngleAxisd(j.flexion, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(b, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(c, Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

double pronation_angle(const Eigen::Isometry3d& X_WF, const Eigen::Vector3d& p_W, const Eigen::Vector3d& ref, Side side) {
  const Eigen::Vector3d now = X_WF.inverse() * p_W;
  const double angle = std::atan2(ref.z() * now.x() - ref.x() * now.z(), ref.x() * now.x() + ref.z() * now.z());
  return side == Side::right ? angle : -angle;
}

Eigen::Vector3d pronation_angle_gradient(const Eigen::Isometry3d& X_WF, const Eigen::Vector3d& p_W, const Eigen::Vector3d& ref, Side side) {
  // angle = atan2(a, b): d angle = (b da - a db) / (a^2 + b^2) in the forearm frame.
  const Eigen::Vector3d n = X_WF.inverse() * p_W;
  const double a = ref.z() * n.x() - ref.x() * n.z(), b = ref.x() * n.x() + ref.z() * n.z();
  if (!(a * a + b * b > 0.0)) return Eigen::Vector3d::Zero();
  const double sign = side == Side::right ? 1.0 : -1.0;
  return sign * X_WF.linear() * (b * Eigen::Vector3d(ref.z(), 0.0, -ref.x()) - a * Eigen::Vector3d(ref.x(), 0.0, ref.z())) / (a * a + b * b);
}

CorPath cor_four_point(const std::vector<double>& flexion, const std::vector<Eigen::Vector3d>& p, const CorOptions& o) {
  CorPath path{"four_point", {}, 0, 0};
  const std::size_t n = std::min(flexion.size(), p.size());
  const double step = o.four_point_span_rad / 3.0;
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t idx[4] = {i, 0, 0, 0};
    bool complete = true;
    for (int k = 1; k < 4 && complete; ++k) {
      std::size_t j = idx[k - 1] + 1;
      while (j < n && std::abs(flexion[j] - flexion[idx[k - 1]]) < step) ++j;
      if (j >= n) complete = false;
      else idx[k] = j;
    }
    if (!complete) break;
    // Equidistance from p0 and pk: 2 (pk - p0) . c = |pk|^2 - |p0|^2, k = 1..3.
    Eigen::MatrixXd A(3, 3);
    Eigen::VectorXd b(3);
    for (int k = 1; k < 4; ++k) {
      A.row(k - 1) = 2.0 * (p[idx[k]] - p[idx[0]]).transpose();
      b[k - 1] = p[idx[k]].squaredNorm() - p[idx[0]].squaredNorm();
    }
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (std::size_t k : idx) centroid += p[k] / 4.0;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::VectorXd& s = svd.singularValues();
    if (!(s[1] > o.rank_tolerance * s[0])) {  // collinear
      ++path.skipped;
      continue;
    }
    // Minimum-norm change from the centroid: along an undetermined normal the centre stays in
    // the points' plane (the circle centre).
    const bool coplanar = !(s[2] > o.coplanar_tolerance * s[1]);
    const Eigen::VectorXd r = svd.matrixU().transpose() * (b - A * centroid);
    Eigen::Vector3d y(r[0] / s[0], r[1] / s[1], coplanar ? 0.0 : r[2] / s[2]);
    const Eigen::Vector3d c = centroid + svd.matrixV() * y;
    if (!c.allFinite()) {
      ++path.skipped;
      continue;
    }
    if (coplanar) ++path.planar;
    CorPoint cp;
    cp.flexion = 0.25 * (flexion[idx[0]] + flexion[idx[1]] + flexion[idx[2]] + flexion[idx[3]]);
    cp.p_A = c;
    cp.radius_m = (p[idx[0]] - cp.p_A).norm();
    path.points.push_back(cp);
  }
  return path;
}

CorPath cor_velocity(const std::vector<double>& flexion, const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& v,
                     const std::vector<Eigen::Vector3d>& w, const CorOptions& o) {
  CorPath path{"velocity", {}, 0, 0};
  const std::size_t n = std::min({flexion.size(), p.size(), v.size(), w.size()});
  for (std::size_t i = 0; i < n; ++i) {
    const double speed = w[i].norm();
    if (!(speed >= o.min_angular_speed_rad_per_s)) {
      ++path.skipped;
      continue;
    }
    const Eigen::Vector3d axis = w[i] / speed;
    const Eigen::Vector3d on_axis = p[i] + w[i].cross(v[i]) / (speed * speed);
    CorPoint cp;
    cp.flexion = flexion[i];
    cp.p_A = on_axis - axis * axis.dot(on_axis);
    cp.radius_m = (v[i] - axis * axis.dot(v[i])).norm() / speed;
    path.points.push_back(cp);
  }
  return path;
}

CorPath cor_window_fit(const std::vector<double>& flexion, const std::vector<Eigen::Isometry3d>& X, const CorOptions& o) {
  CorPath path{"window_fit", {}, 0, 0};
  const std::size_t n = std::min(flexion.size(), X.size());
  const double half = 0.5 * o.window_rad;
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t lo = i, hi = i;
    while (lo > 0 && std::abs(flexion[lo - 1] - flexion[i]) <= half) --lo;
    while (hi + 1 < n && std::abs(flexion[hi + 1] - flexion[i]) <= half) ++hi;
    if (lo == 0 && std::abs(flexion[0] - flexion[i]) < half - 1e-12) continue;        // window cut by the start
    if (hi + 1 == n && std::abs(flexion[n - 1] - flexion[i]) < half - 1e-12) continue;  // ... or the end
    const double span = rotation_between(X[lo].linear(), X[hi].linear());
    if (!(span >= o.min_rotation_rad)) {
      ++path.skipped;
      continue;
    }
    // R_j c_D + t_j = c_A for every pose j: unknowns (c_D, c_A).
    const auto rows = static_cast<Eigen::Index>(3 * (hi - lo + 1));
    Eigen::MatrixXd A(rows, 6);
    Eigen::VectorXd b(rows);
    for (std::size_t j = lo; j <= hi; ++j) {
      const auto r = static_cast<Eigen::Index>(3 * (j - lo));
      A.block<3, 3>(r, 0) = X[j].linear();
      A.block<3, 3>(r, 3) = -Eigen::Matrix3d::Identity();
      b.segment<3>(r) = -X[j].translation();
    }
    Eigen::VectorXd x_ref = Eigen::VectorXd::Zero(6);
    x_ref.head<3>() = X[i].inverse() * Eigen::Vector3d::Zero();  // A's origin carried by D
    Eigen::VectorXd x;
    if (solve_truncated(A, b, x_ref, o.rank_tolerance, x) < 5) {
      ++path.skipped;
      continue;
    }
    CorPoint cp;
    cp.flexion = flexion[i];
    cp.p_A = x.tail<3>();
    path.points.push_back(cp);
  }
  return path;
}

namespace {

// The screw axis of the motion x -> R x + t (R's angle-axis aa, angle > 0): its point nearest
// the origin (Rodrigues) and its direction.
CorPoint screw_axis(const Eigen::AngleAxisd& aa, const Eigen::Vector3d& t, double flexion) {
  const Eigen::Vector3d axis = aa.axis();
  const Eigen::Vector3d t_perp = t - axis * axis.dot(t);
  CorPoint cp;
  cp.flexion = flexion;
  cp.p_A = 0.5 * (t_perp + axis.cross(t_perp) / std::tan(0.5 * aa.angle()));
  cp.axis_A = axis;
  return cp;
}

}  // namespace

CorPath cor_helical_axis(const std::vector<double>& flexion, const std::vector<Eigen::Isometry3d>& X, const CorOptions& o) {
  CorPath path{"helical_axis", {}, 0, 0};
  const std::size_t n = std::min(flexion.size(), X.size());
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t j = i + 1;
    while (j < n && std::abs(flexion[j] - flexion[i]) < o.window_rad) ++j;
    if (j >= n) break;
    const Eigen::Matrix3d R = X[j].linear() * X[i].linear().transpose();
    const Eigen::Vector3d t = X[j].translation() - R * X[i].translation();
    const Eigen::AngleAxisd aa(R);
    if (!(aa.angle() >= o.min_rotation_rad)) {
      ++path.skipped;
      continue;
    }
    path.points.push_back(screw_axis(aa, t, 0.5 * (flexion[i] + flexion[j])));
  }
  return path;
}

bool pose_at(const std::vector<double>& flexion, const std::vector<Eigen::Isometry3d>& X, double f, Eigen::Isometry3d& out) {
  for (std::size_t k = 0; k + 1 < std::min(flexion.size(), X.size()); ++k) {
    const double a = flexion[k], b = flexion[k + 1];
    if (!((a <= f && f <= b) || (b <= f && f <= a)) || a == b) continue;
    const double s = (f - a) / (b - a);
    const Eigen::Quaterniond qa(X[k].linear()), qb(X[k + 1].linear());
    out = Eigen::Isometry3d::Identity();
    out.linear() = qa.slerp(s, qb).toRotationMatrix();
    out.translation() = (1 - s) * X[k].translation() + s * X[k + 1].translation();
    return true;
  }
  return false;
}

CorPath cor_helical_axis_at(const std::vector<double>& flexion, const std::vector<Eigen::Isometry3d>& X, const std::vector<double>& at, double window_rad) {
  CorPath path{"helical_axis", {}, 0, 0};
  for (const double g : at) {
    Eigen::Isometry3d Xi, Xj;
    if (!pose_at(flexion, X, g - 0.5 * window_rad, Xi) || !pose_at(flexion, X, g + 0.5 * window_rad, Xj)) {
      ++path.skipped;
      continue;
    }
    const Eigen::Matrix3d R = Xj.linear() * Xi.linear().transpose();
    const Eigen::Vector3d t = Xj.translation() - R * Xi.translation();
    const Eigen::AngleAxisd aa(R);
    if (!(aa.angle() > 0)) {
      ++path.skipped;
      continue;
    }
    path.points.push_back(screw_axis(aa, t, g));
  }
  return path;
}

PathRange path_range(const CorPath& path) {
  PathRange r;
  for (std::size_t i = 0; i < path.points.size(); ++i)
    for (std::size_t j = i + 1; j < path.points.size(); ++j) {
      const Eigen::Vector3d d = path.points[i].p_A - path.points[j].p_A;
      r.range_3d_m = std::max(r.range_3d_m, d.norm());
      r.range_sagittal_m = std::max(r.range_sagittal_m, d.head<2>().norm());
    }
  return r;
}

AxisMotion axis_motion(const CorPath& path) {
  AxisMotion m;
  std::vector<Eigen::Vector3d> u, p;
  for (const CorPoint& cp : path.points) {
    if (!(cp.axis_A.squaredNorm() > 0.5)) continue;
    // One sense for all: the first axis'.
    u.push_back(u.empty() || cp.axis_A.dot(u.front()) >= 0 ? cp.axis_A : Eigen::Vector3d(-cp.axis_A));
    p.push_back(cp.p_A);
  }
  if (u.empty()) return m;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : u) mean += x;
  mean.normalize();
  // Where each axis pierces the plane through the origin perpendicular to the mean axis.
  std::vector<Eigen::Vector3d> at;
  for (std::size_t k = 0; k < u.size(); ++k) {
    const double along = mean.dot(u[k]);
    if (!(along > 0.5)) {
      ++m.skipped;  // more than 60 deg off the mean: no flexion axis
      continue;
    }
    at.push_back(p[k] - (mean.dot(p[k]) / along) * u[k]);
  }
  for (std::size_t i = 0; i < u.size(); ++i)
    for (std::size_t j = i + 1; j < u.size(); ++j) m.rotation_rad = std::max(m.rotation_rad, std::atan2(u[i].cross(u[j]).norm(), u[i].dot(u[j])));
  for (std::size_t i = 0; i < at.size(); ++i)
    for (std::size_t j = i + 1; j < at.size(); ++j) m.translation_m = std::max(m.translation_m, (at[i] - at[j]).norm());
  m.axes = static_cast<int>(at.size());
  return m;
}

std::vector<Eigen::Isometry3d> smooth_poses(const std::vector<Eigen::Isometry3d>& X, int half_window) {
  if (half_window <= 0) return X;
  std::vector<Eigen::Isometry3d> out(X.size());
  const auto n = static_cast<std::ptrdiff_t>(X.size());
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const std::ptrdiff_t k = std::min<std::ptrdiff_t>({half_window, i, n - 1 - i});
    const Eigen::Quaterniond q0(X[static_cast<std::size_t>(i)].linear());
    Eigen::Vector4d q = Eigen::Vector4d::Zero();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    for (std::ptrdiff_t j = i - k; j <= i + k; ++j) {
      Eigen::Quaterniond qj(X[static_cast<std::size_t>(j)].linear());
      if (qj.dot(q0) < 0) qj.coeffs() = -qj.coeffs();
      q += qj.coeffs();
      t += X[static_cast<std::size_t>(j)].translation();
    }
    Eigen::Quaterniond mean;
    mean.coeffs() = q.normalized();
    out[static_cast<std::size_t>(i)] = Eigen::Translation3d(t / static_cast<double>(2 * k + 1)) * mean;
  }
  return out;
}

std::vector<std::size_t> flexing_branch(const std::vector<double>& flexion, std::size_t first) {
  std::vector<std::size_t> out;
  if (first >= flexion.size()) return out;
  const auto top = std::max_element(flexion.begin() + static_cast<std::ptrdiff_t>(first), flexion.end()) - flexion.begin();
  for (auto i = static_cast<std::ptrdiff_t>(first); i <= top; ++i) out.push_back(static_cast<std::size_t>(i));
  return out;
}

std::vector<double> resample(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& at) {
  std::vector<std::size_t> order(std::min(x.size(), y.size()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> out;
  out.reserve(at.size());
  for (const double a : at) {
    if (order.empty() || !(a >= x[order.front()]) || !(a <= x[order.back()])) {
      out.push_back(kNaN);
      continue;
    }
    const auto hi = std::lower_bound(order.begin(), order.end(), a, [&](std::size_t k, double v) { return x[k] < v; });
    if (hi == order.begin()) {
      out.push_back(y[*hi]);
      continue;
    }
    const std::size_t i1 = *hi, i0 = *(hi - 1);
    const double dx = x[i1] - x[i0];
    out.push_back(dx > 0 ? y[i0] + (a - x[i0]) / dx * (y[i1] - y[i0]) : y[i1]);
  }
  return out;
}

std::vector<double> moment_arm_excursion(const std::vector<double>& flexion, const std::vector<double>& length, const std::vector<double>& at,
                                         double half_window) {
  std::vector<double> out;
  const std::size_t n = std::min(flexion.size(), length.size());
  for (const double a : at) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = flexion[i] - a;
      if (std::abs(dx) > half_window || !std::isfinite(length[i])) continue;
      sx += dx, sy += length[i], sxx += dx * dx, sxy += dx * length[i];
      ++count;
    }
    const double det = count * sxx - sx * sx;
    if (count < 3 || !(det > 1e-12 * count * count)) {
      out.push_back(kNaN);
      continue;
    }
    out.push_back(-(count * sxy - sx * sy) / det);
  }
  return out;
}

double moment_arm_perpendicular(const Eigen::Vector3d& p, const Eigen::Vector3d& u, const Eigen::Vector3d& p_axis, const Eigen::Vector3d& axis) {
  return (p - p_axis).cross(u).dot(axis);
}

int crossing_segment(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& p_axis, const Eigen::Vector3d& axis, const Eigen::Vector3d& arm,
                     const Eigen::Vector3d& forearm) {
  // The two directions flattened onto the plane perpendicular to the axis; the bisecting
  // plane's normal points to the arm's side.
  const Eigen::Vector3d z = axis.normalized();
  auto flat = [&](const Eigen::Vector3d& d) { return Eigen::Vector3d(d - z * z.dot(d)); };
  const Eigen::Vector3d a = flat(arm), f = flat(forearm);
  if (!(a.norm() > 0) || !(f.norm() > 0)) return -1;
  const Eigen::Vector3d n = a.normalized() - f.normalized();
  if (!(n.norm() > 1e-9)) return -1;
  auto side = [&](const Eigen::Vector3d& p) { return (p - p_axis).dot(n) > 0; };
  for (std::size_t k = 0; k + 1 < path.size(); ++k)
    if (side(path[k]) != side(path[k + 1])) return static_cast<int>(k);
  return -1;
}

Peak peak(const std::vector<double>& x, const std::vector<double>& y) {
  Peak best;
  for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
    if (!std::isfinite(y[i])) continue;
    if (!best.found || std::abs(y[i]) > std::abs(best.value)) best = {y[i], x[i], true};
  }
  return best;
}

int reversals(const std::vector<double>& y, double threshold) {
  int count = 0, direction = 0;  // +1 rising, -1 falling, 0 not moved yet
  double start = std::numeric_limits<double>::quiet_NaN(), extreme = start;
  for (double v : y) {
    if (!std::isfinite(v)) continue;
    if (std::isnan(start)) {
      start = extreme = v;
      continue;
    }
    if (direction == 0) {
      if (std::abs(v - start) > threshold) {
        direction = v > start ? 1 : -1;
        extreme = v;
      } else if (std::abs(v - start) > std::abs(extreme - start)) {
        extreme = v;
      }
      continue;
    }
    if (direction * (v - extreme) > 0) {
      extreme = v;
    } else if (direction * (extreme - v) > threshold) {
      ++count;
      direction = -direction;
      extreme = v;
    }
  }
  return count;
}

}  // namespace arthro::sim::analysis
