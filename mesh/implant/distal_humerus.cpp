// The distal humeral hemiarthroplasty: a shell replacing trochlea and capitellum, the surface of
// revolution about the flexion axis of a profile with a trochlear groove and a capitellar
// bulge, on a cylindrical bed (the resected bone's cut).
//
// Frame (implant frame I): x along the flexion axis, pointing lateral (trochlea at -x, capitellum
// at +x); y proximal (towards the shaft); z anterior. The origin is midway between the centres
// of the trochlear sulcus and of the capitellum, both on the axis. The articular arc is centred
// on the distal direction (-y). The axis offsets move and the two angles turn the whole
// component: R = Ry(internal_external) * Rz(varus_valgus), p_placed = R p + offset.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "mesh/implant/family.h"
#include "mesh/implant/revolve.h"

namespace arthro::mesh::implant {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kGrooveWidthMm = 2.0;  ///< capitulotrochlear groove between the two parts

enum Index {
  kCapitellumSagittal, kCapitellumTransverse, kCapitellarWidth, kSulcus, kMedialRidge, kLateralRidge, kTrochlearWidth,
  kOffsetX, kOffsetY, kOffsetZ, kVarusValgus, kInternalExternal, kThickness, kArc, kCount
};

// Radius of the articular surface [mm] at axial position x [mm] (frame I before placement).
struct Profile {
  double Rc, Rct, Wc, Rs, Rm, Rl, Wt;
  double x_sulcus, x_lateral_ridge, x_capitellum;
  explicit Profile(const std::vector<double>& v)
      : Rc(v[kCapitellumSagittal]), Rct(v[kCapitellumTransverse]), Wc(v[kCapitellarWidth]), Rs(v[kSulcus]), Rm(v[kMedialRidge]),
        Rl(v[kLateralRidge]), Wt(v[kTrochlearWidth]) {
    // Sulcus and capitellum centres are Wt/2 + groove + Wc/2 apart, the origin midway.
    const double span = Wt / 2 + kGrooveWidthMm + Wc / 2;
    x_sulcus = -span / 2;
    x_capitellum = span / 2;
    x_lateral_ridge = x_sulcus + Wt / 2;
  }
  double x_min() const { return x_sulcus - Wt / 2; }
  double x_max() const { return x_capitellum + Wc / 2; }
  double capitellum(double x) const { return Rc - Rct + std::sqrt(std::max(0.0, Rct * Rct - (x - x_capitellum) * (x - x_capitellum))); }
  double capitellum_edge() const { return capitellum(x_capitellum - Wc / 2); }
  double operator()(double x) const {
    if (x <= x_lateral_ridge) {
      // sin^2 rises from the sulcus to each ridge with zero slope at both: the ridges are the
      // rims, met square by the end faces (a parabola would leave knife edges there).
      const double u = (x - x_sulcus) / (Wt / 2);
      const double s = std::sin(M_PI / 2 * u);
      return Rs + (u < 0 ? Rm - Rs : Rl - Rs) * s * s;
    }
    const double groove_end = x_lateral_ridge + kGrooveWidthMm;
    if (x < groove_end) {
      const double t = (x - x_lateral_ridge) / kGrooveWidthMm;
      return (1 - t) * Rl + t * capitellum_edge();
    }
    return capitellum(x);
  }
};

class DistalHumerus final : public Family {
 public:
  std::string name() const override { return "distal_humerus"; }
  std::string description() const override {
    return "distal humeral hemiarthroplasty: trochlea and capitellum as one shell swept about the flexion axis";
  }
  std::vector<Parameter> parameters() const override {
    return {
        {"capitellum_sagittal_radius_mm", "mm", 11.6, 8, 16, "radius of the capitellum in the sagittal plane (about the flexion axis)"},
        {"capitellum_transverse_radius_mm", "mm", 14.0, 9, 24, "radius of the capitellum across the axis (transverse curvature)"},
        {"capitellar_width_mm", "mm", 17, 11, 23, "medial-lateral width of the capitellum"},
        {"trochlear_sulcus_radius_mm", "mm", 9.0, 6, 13, "radius of the trochlear groove's floor about the axis"},
        {"medial_ridge_radius_mm", "mm", 12.5, 8, 18, "radius of the medial trochlear ridge about the axis"},
        {"lateral_ridge_radius_mm", "mm", 10.5, 7, 16, "radius of the lateral trochlear ridge about the axis"},
        {"trochlear_width_mm", "mm", 22, 16, 28, "medial-lateral width of the trochlea"},
        {"axis_offset_x_mm", "mm", 0, -3, 3, "shift of the flexion axis along itself (lateral +)"},
        {"axis_offset_y_mm", "mm", 0, -3, 3, "shift of the flexion axis proximal (+) or distal"},
        {"axis_offset_z_mm", "mm", 0, -3, 3, "shift of the flexion axis anterior (+) or posterior"},
        {"axis_varus_valgus_deg", "deg", 0, -10, 10, "tilt of the flexion axis in the coronal plane (about the anterior axis)"},
        {"axis_internal_external_deg", "deg", 0, -10, 10, "turn of the flexion axis in the transverse plane (about the long axis)"},
        {"thickness_mm", "mm", 3, 1, 6, "thinnest radial thickness: the bed is a cylinder this far inside the smallest articular radius"},
        {"articular_arc_deg", "deg", 240, 150, 300, "angle the articular surface wraps about the axis, centred distally"},
    };
  }

  void check(const std::vector<double>& v) const override {
    check_bounds(*this, v);
    const Profile p(v);
    if (v[kSulcus] >= v[kMedialRidge] || v[kSulcus] >= v[kLateralRidge])
      throw InputError("distal_humerus: trochlear_sulcus_radius_mm " + std::to_string(v[kSulcus]) + " must be smaller than both ridges (medial " +
                       std::to_string(v[kMedialRidge]) + ", lateral " + std::to_string(v[kLateralRidge]) + "): the ridges cross the groove");
    if (v[kCapitellumTransverse] <= v[kCapitellarWidth] / 2)
      throw InputError("distal_humerus: capitellum_transverse_radius_mm " + std::to_string(v[kCapitellumTransverse]) +
                       " must exceed half of capitellar_width_mm " + std::to_string(v[kCapitellarWidth]));
    const double min_radius = std::min({v[kSulcus], p.capitellum_edge()});
    if (v[kThickness] > min_radius - 1.0)
      throw InputError("distal_humerus: thickness_mm " + std::to_string(v[kThickness]) + " leaves less than 1 mm inside the smallest articular radius (" +
                       std::to_string(min_radius) + " mm): the inner surface would reach the axis");
  }

  TriMesh make(const std::vector<double>& v, const MakeOptions& options) const override {
    check(v);
    const Profile p(v);
    const double edge_mm = options.edge_m * 1e3;
    if (!(edge_mm > 0.01) || edge_mm > 5) throw InputError("distal_humerus: edge length " + std::to_string(edge_mm) + " mm must be in (0.01, 5] mm");
    const int nx = std::max(24, static_cast<int>(std::ceil((p.x_max() - p.x_min()) / edge_mm)));
    std::vector<Eigen::Vector2d> outer, inner;
    for (int i = 0; i <= nx; ++i) {
      const double x = p.x_min() + (p.x_max() - p.x_min()) * i / nx;
      outer.emplace_back(x, p(x));
    }
    // The bed is a cylinder about the axis, `thickness` inside the smallest articular radius: a
    // radial offset of the profile would meet the end faces at knife edges.
    double r_min = outer.front().y();
    for (const auto& q : outer) r_min = std::min(r_min, q.y());
    for (int i = nx; i >= 0; --i) inner.emplace_back(outer[static_cast<std::size_t>(i)].x(), r_min - v[kThickness]);
    std::vector<Eigen::Vector2d> loop = outer;
    loop.insert(loop.end(), inner.begin(), inner.end());
    const double arc = v[kArc] * kDeg;
    const double r_max = std::max({v[kMedialRidge], v[kLateralRidge], v[kCapitellumSagittal]});
    const int segments = std::max(24, static_cast<int>(std::ceil(arc * r_max / edge_mm)));
    TriMesh m = sweep_strip(loop, -arc / 2, arc / 2, segments);
    place(m, v);
    return m;
  }

  TriMesh resection(const std::vector<double>& v, const MakeOptions& options) const override {
    check(v);
    const Profile p(v);
    const double edge_mm = options.edge_m * 1e3;
    const double r_max = std::max({v[kMedialRidge], v[kLateralRidge], v[kCapitellumSagittal]});
    // From just inside the bed (the implant overlaps the remaining bone there, so no faces
    // coincide) to a margin outside the highest ridge, 1 mm past each end of the implant and
    // over the articular arc less 1 deg at each end.
    const double r_in = bed_radius(v) + kBedOverlapMm, r_out = r_max + kResectionMarginMm;
    const double x0 = p.x_min() - 1.0, x1 = p.x_max() + 1.0;
    const std::vector<Eigen::Vector2d> loop{{x0, r_out}, {x1, r_out}, {x1, r_in}, {x0, r_in}};
    const double half = (v[kArc] / 2 - 1.0) * kDeg;
    const int segments = std::max(24, static_cast<int>(std::ceil(2 * half * r_out / std::max(edge_mm, 0.5))));
    TriMesh m = sweep_strip(loop, -half, half, segments);
    place(m, v);
    return m;
  }

  double articular_distance(const std::vector<double>& v, const Eigen::Vector3d& p_I) const override {
    const Profile p(v);
    const Eigen::Vector3d q = rotation(v).transpose() * (p_I * 1e3 - Eigen::Vector3d(v[kOffsetX], v[kOffsetY], v[kOffsetZ]));
    const double r = std::hypot(q.y(), q.z());
    const double x = std::clamp(q.x(), p.x_min(), p.x_max());
    return std::hypot(q.x() - x, r - p(x)) * 1e-3;
  }

  bool flexion_axis(const std::vector<double>& v, Eigen::Vector3d& point_I, Eigen::Vector3d& direction_I) const override {
    point_I = Eigen::Vector3d(v[kOffsetX], v[kOffsetY], v[kOffsetZ]) * 1e-3;
    direction_I = rotation(v) * Eigen::Vector3d::UnitX();
    return true;
  }

 private:
  static constexpr double kBedOverlapMm = 0.3;
  static constexpr double kResectionMarginMm = 5.0;

  static double bed_radius(const std::vector<double>& v) {
    const Profile p(v);
    const int n = 400;
    double r_min = p(p.x_min());
    for (int i = 1; i <= n; ++i) r_min = std::min(r_min, p(p.x_min() + (p.x_max() - p.x_min()) * i / n));
    return r_min - v[kThickness];
  }
  static Eigen::Matrix3d rotation(const std::vector<double>& v) {
    return (Eigen::AngleAxisd(v[kInternalExternal] * kDeg, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(v[kVarusValgus] * kDeg, Eigen::Vector3d::UnitZ()))
        .toRotationMatrix();
  }
  // Turns and moves a mesh in mm from the unplaced frame to frame I, in metres.
  static void place(TriMesh& m, const std::vector<double>& v) {
    const Eigen::RowVector3d offset(v[kOffsetX], v[kOffsetY], v[kOffsetZ]);
    m.V = ((m.V * rotation(v).transpose()).rowwise() + offset) * 1e-3;
  }
};

}  // namespace

const Family& distal_humerus_family() {
  static const DistalHumerus family;
  return family;
}

}  // namespace arthro::mesh::implant
