#include "sim/cartilage.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "mesh/normals.h"

namespace arthro::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void check(const ConformingCartilage& c, const std::string& where) {
  auto fail = [&](const char* key, double value, const char* why) {
    std::ostringstream msg;
    msg << where << "." << key << ": " << why << ", got " << value;
    throw InputError(msg.str());
  };
  if (!(c.clearance_m >= 0 && c.clearance_m <= 5e-3)) fail("clearance_mm", c.clearance_m * 1e3, "must be in [0, 5]");
  if (!(c.min_m > 0 && c.min_m <= 10e-3)) fail("min_mm", c.min_m * 1e3, "must be in (0, 10]");
  if (!(c.max_m >= c.min_m && c.max_m <= 10e-3)) fail("max_mm", c.max_m * 1e3, "must be in [min_mm, 10]");
  if (!std::isfinite(c.flexion_lo_rad) || !std::isfinite(c.flexion_hi_rad) || !(c.flexion_hi_rad > c.flexion_lo_rad))
    fail("flexion_deg", (c.flexion_hi_rad - c.flexion_lo_rad) * 180.0 / M_PI, "the arc must end above its start (its span)");
  if (!(c.step_rad > 0 && c.step_rad <= 0.5236)) fail("step_deg", c.step_rad * 180.0 / M_PI, "must be in (0, 30]");
  if (!(c.congruence_m > 0 && c.congruence_m <= 10e-3)) fail("congruence_mm", c.congruence_m * 1e3, "must be in (0, 10]");
  if (!(c.fill_bone_m >= 0 && c.fill_bone_m <= 10e-3)) fail("fill_bone_mm", c.fill_bone_m * 1e3, "must be in [0, 10]");
  if (c.axis == ConformingCartilage::Axis::given && !(c.axis_P.point.allFinite() && c.axis_P.direction.allFinite() && c.axis_P.direction.norm() > 1e-9))
    fail("axis.direction", c.axis_P.direction.norm(), "must be a finite, non-zero vector (its length)");
}

// At each chosen region vertex: the thickness it needs against the partner it comes nearest
// (its distance at the arc's closest approach, less that partner's layer and the clearance),
// and how much that partner's distance varies over the arc.
struct Need {
  std::vector<double> thickness, spread;
  std::vector<bool> turning;  // the nearest partner is one the arc turns against
};

Need need_of(const ShapedBone& bone, const Eigen::MatrixX3d& P_B, const FlexionAxis& axis, const std::vector<double>& turns) {
  const auto n = static_cast<std::size_t>(P_B.rows());
  Need out{std::vector<double>(n, kInf), std::vector<double>(n, 0.0), std::vector<bool>(n, false)};
  for (const CartilagePartner& partner : bone.partners) {
    std::vector<double> lo(n, kInf), hi(n, -kInf);
    const std::vector<double> once{0.0};
    for (const double turn : partner.turns ? turns : once) {
      const Eigen::Isometry3d T = Eigen::Translation3d(axis.point) * Eigen::AngleAxisd(turn, axis.direction) * Eigen::Translation3d(-axis.point);
      const Eigen::Isometry3d X_PB = partner.X_WP.inverse() * (partner.turns ? T : Eigen::Isometry3d::Identity()) * bone.X_WB;
      const Eigen::MatrixX3d Q = ((X_PB.linear() * P_B.transpose()).colwise() + X_PB.translation()).transpose();
      const std::vector<double> d = partner.distance->values(Q);
      for (std::size_t i = 0; i < n; ++i) lo[i] = std::min(lo[i], d[i]), hi[i] = std::max(hi[i], d[i]);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double t = lo[i] - partner.layer_m - bone.settings.clearance_m;
      if (t < out.thickness[i]) out.thickness[i] = t, out.spread[i] = hi[i] - lo[i], out.turning[i] = partner.turns;
    }
  }
  return out;
}

std::vector<Eigen::Index> region_vertices(const ShapedBone& bone) {
  std::vector<Eigen::Index> out;
  for (Eigen::Index v = 0; v < bone.contact->num_vertices(); ++v)
    if (bone.region->contains(bone.contact->V.row(v).transpose())) out.push_back(v);
  return out;
}

Eigen::MatrixX3d rows_of(const TriMesh& mesh, const std::vector<Eigen::Index>& vertices) {
  Eigen::MatrixX3d P(static_cast<Eigen::Index>(vertices.size()), 3);
  for (std::size_t i = 0; i < vertices.size(); ++i) P.row(static_cast<Eigen::Index>(i)) = mesh.V.row(vertices[i]);
  return P;
}

}  // namespace

std::vector<double> arc_turns(const ConformingCartilage& c, double flexion0_rad, const std::string& where) {
  check(c, where);
  const int poses = 1 + static_cast<int>(std::ceil((c.flexion_hi_rad - c.flexion_lo_rad) / c.step_rad - 1e-9));
  std::vector<double> out;
  for (int j = 0; j < poses; ++j) out.push_back(c.flexion_lo_rad + (c.flexion_hi_rad - c.flexion_lo_rad) * j / std::max(1, poses - 1) - flexion0_rad);
  // The spec's own pose too (the model starts there), when the arc does not hold it.
  if (flexion0_rad < c.flexion_lo_rad || flexion0_rad > c.flexion_hi_rad) out.push_back(0.0);
  return out;
}

namespace {

// The vertices the axis is judged by: those that meet a turning partner within reach of the
// thickest layer (with a millimetre to spare), at most kFitPoints per bone, with the arc's turns
// (every one, or at most kFitPoses of them for the search). Their cost is the product.
constexpr std::size_t kFitPoints = 200, kFitPoses = 8;
struct FitPoints {
  const ShapedBone* bone;
  Eigen::MatrixX3d P_B;
  std::vector<double> turns;
};

std::vector<FitPoints> fit_points(const std::vector<ShapedBone>& bones, const FlexionAxis& at, bool few_poses, int& count) {
  std::vector<FitPoints> out;
  count = 0;
  for (const ShapedBone& bone : bones) {
    const std::vector<Eigen::Index> region = region_vertices(bone);
    const Need need = need_of(bone, rows_of(*bone.contact, region), at, bone.turns_rad);
    std::vector<Eigen::Index> near;
    for (std::size_t i = 0; i < region.size(); ++i)
      if (need.turning[i] && need.thickness[i] <= bone.settings.max_m + bone.settings.fill_bone_m + 1e-3) near.push_back(region[i]);
    const std::size_t stride = std::max<std::size_t>(1, (near.size() + kFitPoints - 1) / kFitPoints);
    std::vector<Eigen::Index> kept;
    for (std::size_t i = 0; i < near.size(); i += stride) kept.push_back(near[i]);
    std::vector<double> turns = bone.turns_rad;
    if (few_poses) {
      turns.clear();
      const std::size_t every = std::max<std::size_t>(1, (bone.turns_rad.size() + kFitPoses - 1) / kFitPoses);
      for (std::size_t j = 0; j < bone.turns_rad.size(); j += every) turns.push_back(bone.turns_rad[j]);
      if (turns.back() != bone.turns_rad.back()) turns.push_back(bone.turns_rad.back());
    }
    if (!kept.empty()) out.push_back({&bone, rows_of(*bone.contact, kept), turns}), count += static_cast<int>(kept.size());
  }
  return out;
}

// Mean spread of the nearest turning partner's distance over the arc about `axis`.
double mean_spread(const std::vector<FitPoints>& points, const FlexionAxis& axis) {
  double sum = 0.0;
  int count = 0;
  for (const FitPoints& p : points) {
    const Need need = need_of(*p.bone, p.P_B, axis, p.turns);
    for (std::size_t i = 0; i < need.spread.size(); ++i)
      if (need.turning[i]) sum += need.spread[i], ++count;
  }
  return count > 0 ? sum / count : 0.0;
}

// The axis' angle from the frame's axis and its offset from the frame's point.
void relate(CartilageAxis& a, const FlexionAxis& frame) {
  const Eigen::Vector3d d = a.axis.direction;
  a.angle_from_frame_rad = std::acos(std::clamp(d.dot(frame.direction.normalized()), -1.0, 1.0));
  const Eigen::Vector3d r = a.axis.point - frame.point;
  a.offset_from_centre_m = (r - r.dot(d) * d).norm();
}

}  // namespace

CartilageAxis fit_flexion_axis(const std::vector<ShapedBone>& bones, const FlexionAxis& start) {
  CartilageAxis out;
  out.axis = start;
  out.source = CartilageAxis::Source::fitted;
  const std::vector<FitPoints> points = fit_points(bones, start, true, out.points);
  if (points.empty()) return out;
  auto spread = [&](const FlexionAxis& axis) {
    ++out.evaluations;
    return mean_spread(points, axis);
  };
  // Pattern search over two tilts of the direction and two shifts of the point, across it.
  const Eigen::Vector3d d0 = start.direction.normalized();
  const Eigen::Vector3d e1 = d0.unitOrthogonal(), e2 = d0.cross(e1);
  auto axis_of = [&](const Eigen::Vector4d& x) {
    FlexionAxis a;
    a.direction = (Eigen::AngleAxisd(x[0], e1) * Eigen::AngleAxisd(x[1], e2) * d0).normalized();
    a.point = start.point + x[2] * e1 + x[3] * e2;
    return a;
  };
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  double best = spread(start);
  out.spread_frame_m = best;
  double angle_step = 2.0 * M_PI / 180.0, shift_step = 1e-3;
  while (angle_step > 0.02 * M_PI / 180.0 && out.evaluations < 400) {
    bool moved = false;
    for (int k = 0; k < 4; ++k)
      for (const double sign : {1.0, -1.0}) {
        Eigen::Vector4d y = x;
        y[k] += sign * (k < 2 ? angle_step : shift_step);
        const double s = spread(axis_of(y));
        if (s < best) best = s, x = y, moved = true;
      }
    if (!moved) angle_step *= 0.5, shift_step *= 0.5;
  }
  out.axis = axis_of(x);
  out.spread_m = best;
  relate(out, start);
  return out;
}

CartilageAxis axis_spread(const std::vector<ShapedBone>& bones, const FlexionAxis& axis, const FlexionAxis& frame, CartilageAxis::Source source) {
  CartilageAxis out;
  out.axis = axis;
  out.source = source;
  out.evaluations = 2;
  // Measured as the fit measures its start and its result: on the vertices near the partner
  // about the frame's axis, at the fit's few poses of the arc.
  const std::vector<FitPoints> points = fit_points(bones, frame, true, out.points);
  out.spread_m = mean_spread(points, axis);
  out.spread_frame_m = mean_spread(points, frame);
  relate(out, frame);
  return out;
}

TriMesh conform_cartilage(const ShapedBone& bone, const FlexionAxis& axis, CartilageReport& report) {
  check(bone.settings, bone.where);
  const ConformingCartilage& c = bone.settings;
  const TriMesh& contact = *bone.contact;
  report = CartilageReport{};
  report.conformed = true;
  const std::vector<Eigen::Index> region = region_vertices(bone);
  report.vertices = static_cast<int>(region.size());
  if (region.empty() || bone.partners.empty()) return contact;
  const Need need = need_of(bone, rows_of(contact, region), axis, bone.turns_rad);

  const std::vector<double> area = mesh::vertex_areas(contact);
  const Eigen::MatrixX3d N = mesh::vertex_normals(contact);
  TriMesh out = contact;
  double region_area = 0.0, conforming_area = 0.0, weighted = 0.0;
  report.thickness_min_m = kInf;
  for (std::size_t i = 0; i < region.size(); ++i) {
    const Eigen::Index v = region[i];
    const double a = area[static_cast<std::size_t>(v)];
    region_area += a;
    if (!(need.spread[i] <= c.congruence_m) || !(need.thickness[i] <= c.max_m + c.fill_bone_m)) continue;
    const double t = std::clamp(need.thickness[i], c.min_m, c.max_m);
    ++report.conforming;
    report.at_min += need.thickness[i] < c.min_m;
    report.at_max += need.thickness[i] >= c.max_m;
    // The cartilage surface where the layer's thickness puts it, or (cutting the bone back or
    // building it up) at the clearance the vertex needs.
    double surface = t;
    if (need.thickness[i] > c.max_m) {
      surface = need.thickness[i];
      ++report.filled;
      report.fill_max_m = std::max(report.fill_max_m, need.thickness[i] - c.max_m);
    } else if (c.cut_bone && need.thickness[i] < c.min_m) {
      surface = need.thickness[i];
      ++report.cut;
      report.cut_max_m = std::max(report.cut_max_m, c.min_m - need.thickness[i]);
    } else {
      report.interference_m = std::max(report.interference_m, c.min_m - need.thickness[i]);
    }
    report.thickness_min_m = std::min(report.thickness_min_m, t);
    report.thickness_max_m = std::max(report.thickness_max_m, t);
    weighted += a * t;
    conforming_area += a;
    out.V.row(v) += (surface - bone.nominal_m) * N.row(v);
  }
  if (report.conforming == 0) report.thickness_min_m = 0.0;
  report.area_fraction = region_area > 0 ? conforming_area / region_area : 0.0;
  report.thickness_mean_m = conforming_area > 0 ? weighted / conforming_area : 0.0;
  return out;
}

TriMesh cartilage_surface(const TriMesh& contact_B, double layer_m) {
  TriMesh out = contact_B;
  out.V += layer_m * mesh::vertex_normals(contact_B);
  return out;
}

}  // namespace arthro::sim
