#include "pipeline/joint_adapt.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/number_text.h"
#include "common/parallel.h"
#include "common/units.h"
#include "common/version.h"
#include "mesh/decimate.h"
#include "mesh/implant/install.h"
#include "mesh/mesh_io.h"
#include "mesh/register.h"
#include "mesh/signed_distance.h"
#include "mesh/topology.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/joint_config.h"
#include "pipeline/report.h"

namespace arthro::pipeline {

namespace {

using nlohmann::json;
constexpr double kMm = 1e-3;

// The mirror that makes a right bone a left one: the body frames' Z (medio-lateral) reversed.
const Eigen::Matrix3d& mirror() {
  static const Eigen::Matrix3d M = Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal();
  return M;
}

Eigen::Isometry3d mirrored(const Eigen::Isometry3d& X) {
  Eigen::Isometry3d Y = Eigen::Isometry3d::Identity();
  Y.linear() = mirror() * X.linear() * mirror();
  Y.translation() = mirror() * X.translation();
  return Y;
}

// A mesh moved (or mirrored) into another frame, its faces kept turned outwards.
TriMesh moved(const TriMesh& m, const Eigen::Matrix3d& A, const Eigen::Vector3d& p = Eigen::Vector3d::Zero()) {
  mesh::implant::Placement to;
  to.A_BI = A;
  to.p_BI = p;
  return mesh::implant::place(m, to);
}

TriMesh at_most(const TriMesh& m, int faces) {
  if (m.num_faces() <= faces) return m;
  mesh::DecimateConfig c;
  c.cost = mesh::DecimateCost::garland_heckbert;
  c.target_faces = faces;
  Progress quiet;
  return mesh::decimate(m, c, quiet).mesh;
}

json mm3(const Eigen::Vector3d& p_m) { return {round_to(p_m.x() / kMm, 4), round_to(p_m.y() / kMm, 4), round_to(p_m.z() / kMm, 4)}; }

// A number with a fixed count of decimals (the spec's millimetres to the micrometre).
std::string fixed_text(double v, int decimals) {
  char text[40];
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  return text;
}

// A YAML flow sequence of three numbers in mm, written to the micrometre.
YAML::Node yaml_mm(const Eigen::Vector3d& p_m) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (int k = 0; k < 3; ++k) n.push_back(fixed_text(p_m[k] / kMm, 3));
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

Eigen::Vector3d yaml_vec(const YAML::Node& n) { return Eigen::Vector3d(n[0].as<double>(), n[1].as<double>(), n[2].as<double>()) * kMm; }

// One template bone and what its registration made of it.
struct Bone {
  const sim::BoneSpec* spec = nullptr;
  std::string input;            // the patient's mesh file
  TriMesh patient;              // as read [m], the patient's frame
  TriMesh tmpl;                 // the template's mesh [m], body frame, mirrored when the arm is
  mesh::Registration reg;
  Eigen::Isometry3d X_WB_template = Eigen::Isometry3d::Identity();  // mirrored when the arm is
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();           // the patient's
  Eigen::Isometry3d input_from_body = Eigen::Isometry3d::Identity();
  double scale = 1.0;           // the affine map's mean scale
  double volume_ratio = 1.0;
  json points = json::array();  // every point carried on it, for the report
  std::unique_ptr<mesh::SignedDistance> template_surface, patient_surface;  // of tmpl and body, for how far a point is off the bone
  TriMesh body;                 // the patient's mesh in its new body frame [m]
  double seat_rms_m = 0.0;      // the carried points from the partners' carries, after seating
  double seat_start_gap_rms_m = 0.0, seat_gap_rms_m = 0.0;  // the articular gaps from the template's, before and after
  std::string seated_on;
  int seat_points = 0;
};

struct Carrier {
  std::vector<Bone>& bones;
  bool mirror_arm;
  Bone& bone(const std::string& name, const std::string& where) {
    for (Bone& b : bones)
      if (b.spec->name == name) return b;
    throw InputError(where + ": no bone named '" + name + "'");
  }
  // A template point of the bone (body frame [m], as the template spec has it) in the
  // patient's body frame.
  Eigen::Vector3d carry(Bone& b, const Eigen::Vector3d& p, const std::string& key) {
    const Eigen::Vector3d q = mirror_arm ? Eigen::Vector3d(mirror() * p) : p;
    const Eigen::Vector3d carried = b.input_from_body.inverse() * b.reg(q);
    const Eigen::Vector3d similar = b.reg.scale * (b.reg.rotation * q) + b.reg.translation;
    if (!b.template_surface) b.template_surface = std::make_unique<mesh::SignedDistance>(b.tmpl);
    if (!b.patient_surface) b.patient_surface = std::make_unique<mesh::SignedDistance>(b.body);
    b.points.push_back({{"key", key},
                        {"template_mm", mm3(p)},
                        {"off_surface_mm", round_to((*b.template_surface)(q) / kMm, 3)},
                        {"patient_off_surface_mm", round_to((*b.patient_surface)(carried) / kMm, 3)},
                        {"patient_mm", mm3(carried)},
                        {"moved_mm", round_to((carried - q).norm() / kMm, 4)},
                        {"deformation_mm", round_to((b.reg(q) - similar).norm() / kMm, 4)}});
    return carried;
  }
};

// Places a moving bone on the bones placed before it. Its vertices within `reach` of them at the
// template's pose (of a fixed bone: its articular region's only) are carried by its own
// registration and by the nearest placed bone's; the pose that brings the first onto the second
// starts a Gauss-Newton fit that gives each vertex the distance to its partner's surface it had
// in the template.
void seat(Bone& b, const std::vector<Bone*>& placed, bool mirror_arm) {
  constexpr double reach = 5e-3;
  std::vector<std::unique_ptr<mesh::SignedDistance>> template_surfaces, patient_surfaces;
  for (const Bone* q : placed) {
    template_surfaces.push_back(std::make_unique<mesh::SignedDistance>(q->tmpl));
    patient_surfaces.push_back(std::make_unique<mesh::SignedDistance>(q->body));
  }
  const mesh::SignedDistance own(b.body);
  struct Pair {
    Eigen::Vector3d from, to;  // the carried point (patient body frame, on its surface) and where the partner's carry puts it (world)
    std::size_t partner;
    double gap;  // its distance to the partner's surface at the template's pose
  };
  std::vector<Pair> pairs;
  std::map<std::string, int> used;
  for (Eigen::Index v = 0; v < b.tmpl.num_vertices(); ++v) {
    const Eigen::Vector3d p = b.tmpl.V.row(v).transpose();  // mirrored body frame when the arm is
    const Eigen::Vector3d p_spec = mirror_arm ? Eigen::Vector3d(mirror() * p) : p;
    const bool articular = b.spec->articular.spheres.empty() || b.spec->articular.contains(p_spec);
    const Eigen::Vector3d w = b.X_WB_template * p;
    double nearest = reach, gap = 0.0;
    int partner = -1;
    for (std::size_t i = 0; i < placed.size(); ++i) {
      // On a fixed bone only the articular region seats; against another forearm bone every
      // vertex does (the radius meets the ulna at both ends: the radial notch and the
      // distal radioulnar joint, which hold its long axis).
      if (placed[i]->spec->fixed && !articular) continue;
      const double d = (*template_surfaces[i])(placed[i]->X_WB_template.inverse() * w);
      if (std::abs(d) < nearest) nearest = std::abs(d), partner = static_cast<int>(i), gap = d;
    }
    if (partner < 0) continue;
    const Bone& q = *placed[static_cast<std::size_t>(partner)];
    pairs.push_back({own.nearest(b.input_from_body.inverse() * b.reg(p)).point,
                     q.X_WB * (q.input_from_body.inverse() * q.reg(q.X_WB_template.inverse() * w)), static_cast<std::size_t>(partner), gap});
    ++used[q.spec->name];
  }
  if (pairs.size() < 10)
    throw ProcessError("bone '" + b.spec->name + "': only " + std::to_string(pairs.size()) +
                       " of its articular vertices are within 5 mm of the bones placed before it at the template's pose: it cannot be seated on them");
  // Start: the rigid fit of the carried points onto the partners' carries of the same points.
  std::vector<Eigen::Vector3d> from, to;
  for (const Pair& pr : pairs) from.push_back(pr.from), to.push_back(pr.to);
  Eigen::Isometry3d X = mesh::fit_rigid(from, to);
  // Then the articular surfaces: each point as far from its partner's surface as it was in the
  // template (Gauss-Newton on the pose), the point fit kept with a small weight for the
  // directions the surfaces leave free (turning about the flexion axis).
  constexpr double kPointWeight = 0.01;
  auto gaps = [&](const Eigen::Isometry3d& pose, std::vector<double>* r, std::vector<Eigen::Vector3d>* normal) {
    double sum = 0.0;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const Bone& q = *placed[pairs[i].partner];
      const Eigen::Vector3d local = q.X_WB.inverse() * (pose * pairs[i].from);
      mesh::SignedDistance::Nearest on{};
      const double d = (*patient_surfaces[pairs[i].partner])(local, on);
      const Eigen::Vector3d off = local - on.point;
      if (r) (*r)[i] = d - pairs[i].gap;
      if (normal) (*normal)[i] = q.X_WB.linear() * (off.norm() > 0.0 ? Eigen::Vector3d((d < 0 ? -1.0 : 1.0) * off / off.norm()) : Eigen::Vector3d::Zero());
      sum += (d - pairs[i].gap) * (d - pairs[i].gap);
    }
    return std::sqrt(sum / static_cast<double>(pairs.size()));
  };
  std::vector<double> r(pairs.size());
  std::vector<Eigen::Vector3d> n(pairs.size());
  b.seat_start_gap_rms_m = gaps(X, nullptr, nullptr);
  for (int it = 0; it < 30; ++it) {
    gaps(X, &r, &n);
    Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
    for (const Pair& pr : pairs) pivot += X * pr.from;
    pivot /= static_cast<double>(pairs.size());
    Eigen::Matrix<double, 6, 6> N = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const Eigen::Vector3d y = X * pairs[i].from, arm = y - pivot;
      Eigen::Matrix<double, 6, 1> J;
      J << arm.cross(n[i]), n[i];
      N += J * J.transpose();
      g += J * r[i];
      Eigen::Matrix<double, 3, 6> Jp;
      Jp << -(Eigen::Matrix3d() << 0, -arm.z(), arm.y(), arm.z(), 0, -arm.x(), -arm.y(), arm.x(), 0).finished(), Eigen::Matrix3d::Identity();
      N += kPointWeight * Jp.transpose() * Jp;
      g += kPointWeight * Jp.transpose() * (y - pairs[i].to);
    }
    const Eigen::Matrix<double, 6, 1> step = -N.ldlt().solve(g);
    Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
    if (step.head<3>().norm() > 0) D.linear() = Eigen::AngleAxisd(step.head<3>().norm(), step.head<3>().normalized()).toRotationMatrix();
    D.translation() = pivot - D.linear() * pivot + step.tail<3>();
    X = D * X;
    if (step.tail<3>().norm() < 1e-9 && step.head<3>().norm() < 1e-7) break;
  }
  b.X_WB = X;
  b.seat_gap_rms_m = gaps(X, nullptr, nullptr);
  double sum = 0.0;
  for (const Pair& pr : pairs) sum += (X * pr.from - pr.to).squaredNorm();
  b.seat_rms_m = std::sqrt(sum / static_cast<double>(pairs.size()));
  b.seat_points = static_cast<int>(pairs.size());
  for (const auto& [name, count] : used) b.seated_on += (b.seated_on.empty() ? "" : ", ") + name + " (" + std::to_string(count) + ")";
}

json residuals_json(const mesh::SurfaceResiduals& r) {
  return {{"mean", round_to(r.mean_m / kMm, 4)}, {"p95", round_to(r.p95_m / kMm, 4)}, {"max", round_to(r.max_m / kMm, 4)}};
}

json isometry_json(const Eigen::Isometry3d& X) {
  json R = json::array();
  for (int i = 0; i < 3; ++i) R.push_back({round_to(X.linear()(i, 0), 9), round_to(X.linear()(i, 1), 9), round_to(X.linear()(i, 2), 9)});
  return {{"rotation", R}, {"translation_mm", mm3(X.translation())}};
}

void set_pose(YAML::Node bone, const Eigen::Isometry3d& X) {
  bone["position_mm"] = yaml_mm(X.translation());
  // Body-fixed X-Y-Z, as the spec reads them: of the two triples that give the rotation, the one
  // nearer zero (Eigen returns the first angle in [0, pi]).
  Eigen::Vector3d a = X.linear().eulerAngles(0, 1, 2);
  const Eigen::Vector3d other(a.x() - M_PI, M_PI - a.y(), a.z() + M_PI);
  auto wrap = [](Eigen::Vector3d v) {
    for (int k = 0; k < 3; ++k) v[k] = std::remainder(v[k], 2.0 * M_PI);
    return v;
  };
  if (wrap(other).cwiseAbs().maxCoeff() < wrap(a).cwiseAbs().maxCoeff()) a = wrap(other);
  else a = wrap(a);
  YAML::Node r(YAML::NodeType::Sequence);
  for (int k = 0; k < 3; ++k) r.push_back(fixed_text(a[k] * 180.0 / M_PI, 5));
  r.SetStyle(YAML::EmitterStyle::Flow);
  bone["rotation_deg"] = r;
}

// The affine map's largest axis scale over its smallest (the polynomial and deformation stages
// carry the affine stage's axis scales on).
double anisotropy(const mesh::Registration& r) { return r.axis_scales.maxCoeff() / r.axis_scales.minCoeff(); }

}  // namespace

int run_joint_adapt(const AdaptOptions& o, Verbosity verbosity) {
  check_output(o.out, o.template_spec);
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.template_spec);
  if (!(o.max_p95_mm > 0 && o.max_p95_mm <= 100)) throw InputError("--max-p95-mm must be in (0, 100], got " + std::to_string(o.max_p95_mm));
  if (!(o.max_distance_mm >= o.max_p95_mm && o.max_distance_mm <= 1000))
    throw InputError("--max-distance-mm must be in [--max-p95-mm, 1000], got " + std::to_string(o.max_distance_mm));
  if (!(o.max_anisotropy >= 1 && o.max_anisotropy <= 100)) throw InputError("--max-anisotropy must be in [1, 100], got " + number_text(o.max_anisotropy));
  if (o.faces < 500 || o.faces > 200000) throw InputError("--faces must be in [500, 200000], got " + std::to_string(o.faces));
  if (!o.side.empty() && o.side != "left" && o.side != "right") throw InputError("--side must be left or right, got '" + o.side + "'");
  const LengthUnit units = parse_length_unit(o.units, "--units");

  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const sim::JointSpec spec = load_joint_spec(o.template_spec);
  YAML::Node root = YAML::LoadFile(o.template_spec);  // the same file, for writing back everything else as it is

  std::map<std::string, std::string> given;
  for (const std::string& entry : o.bones) {
    const auto eq = entry.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == entry.size()) throw InputError("--bone takes NAME=MESH, got '" + entry + "'");
    const std::string name = entry.substr(0, eq);
    if (!given.emplace(name, entry.substr(eq + 1)).second) throw InputError("--bone " + name + " is given twice");
  }
  std::vector<Bone> bones(spec.anatomy.bones.size());
  for (std::size_t i = 0; i < bones.size(); ++i) {
    const sim::BoneSpec& b = spec.anatomy.bones[i];
    if (!given.count(b.name)) throw InputError(o.template_spec, "bones." + b.name, "no patient mesh for this bone: give --bone " + b.name + "=MESH");
    if (!b.articular_surface.family.empty())
      throw InputError(o.template_spec, "bones." + b.name + ".articular_surface",
                       "a fit to the template's own bone, which adapt cannot carry: remove the key, adapt, then refit on the patient (arthro implant fit)");
    bones[i].spec = &b;
    bones[i].input = given[b.name];
    given.erase(b.name);
  }
  if (!given.empty()) throw InputError("--bone " + given.begin()->first + ": the template " + o.template_spec + " has no bone of that name");

  {
    auto step = progress.step("read");
    for (Bone& b : bones) {
      b.patient = mesh::read_mesh(b.input, units);
      const mesh::Topology t = mesh::topology(b.patient);
      if (!t.closed_manifold())
        throw InputError(b.input, "", "the patient's " + b.spec->name + " is not a closed surface (" + std::to_string(t.boundary_edges) + " boundary edges, " +
                                          std::to_string(t.non_manifold_edges) + " non-manifold edges): repair it first (arthro repair)");
      b.tmpl = mesh::read_mesh(b.spec->mesh_file, b.spec->units);
    }
  }

  // Which side: as asked, or the one whose affine fit leaves the patient's bones nearer.
  const std::string template_side = spec.anatomy.roles.side == sim::analysis::Side::left ? "left" : "right";
  json side_report = {{"template", template_side}};
  std::vector<TriMesh> fit_tmpl(bones.size()), fit_patient(bones.size());
  for (std::size_t i = 0; i < bones.size(); ++i) {
    fit_tmpl[i] = at_most(bones[i].tmpl, o.faces);
    fit_patient[i] = at_most(bones[i].patient, o.faces);
  }
  // Each bone's registration starts with its affine stage. When the side is to be decided, that
  // stage runs for both sides (of every bone at once, on all cores) and the chosen side's is
  // carried on below rather than fitted again.
  bool mirror_arm = false;
  std::vector<mesh::Registration> affine;
  if (!o.side.empty()) {
    mirror_arm = o.side != template_side;
    side_report["decided_by"] = "--side";
  } else {
    auto step = progress.step("side");
    // The affine fit's mean distance both ways: what is left once size and proportions are
    // taken out is shape, and a mirror image's shape is the other side's.
    std::vector<mesh::Registration> fit(2 * bones.size());
    parallel_tasks(fit.size(), [&](std::size_t k) {
      const std::size_t i = k / 2;
      fit[k] = k % 2 == 0 ? mesh::register_affine(fit_tmpl[i], fit_patient[i]) : mesh::register_affine(moved(fit_tmpl[i], mirror()), fit_patient[i]);
    });
    auto mean = [](const mesh::Registration& r) { return 0.5 * (r.template_to_patient.mean_m + r.patient_to_template.mean_m); };
    double as_is = 0.0, flipped = 0.0;
    for (std::size_t i = 0; i < bones.size(); ++i) {
      as_is += mean(fit[2 * i]);
      flipped += mean(fit[2 * i + 1]);
    }
    mirror_arm = flipped < as_is;
    for (std::size_t i = 0; i < bones.size(); ++i) affine.push_back(std::move(fit[2 * i + (mirror_arm ? 1 : 0)]));
    side_report["decided_by"] = "fit";
    side_report["affine_mean_distance_mm"] = {{"as_is", round_to(as_is / static_cast<double>(bones.size()) / kMm, 4)},
                                              {"mirrored", round_to(flipped / static_cast<double>(bones.size()) / kMm, 4)}};
  }
  const std::string patient_side = mirror_arm ? (template_side == "left" ? "right" : "left") : template_side;
  side_report["patient"] = patient_side;
  side_report["mirrored"] = mirror_arm;

  json report = {{"command", "joint adapt"},
                 {"arthro_version", kVersion},
                 {"template", o.template_spec},
                 {"side", side_report},
                 {"bounds_mm", {{"p95", o.max_p95_mm}, {"max", o.max_distance_mm}}},
                 {"max_anisotropy", o.max_anisotropy}};
  json bones_json = json::object();
  std::string failures;
  // A bone that does not fit: the report (when asked for) says which and why, and nothing else is
  // written.
  auto fail = [&](const std::string& why) {
    report["bones"] = bones_json;
    report["ok"] = false;
    report["failure"] = why;
    add_steps(report, progress);
    if (!o.json_path.empty()) write_json(o.json_path, report);
    throw ProcessError("the template's bones do not fit the patient's within the bounds: " + why + ". Is each mesh the bone it is given as? No file written");
  };
  {
    // The bones' registrations, one per core (each is deterministic on its own).
    auto step = progress.step("register");
    for (std::size_t i = 0; i < bones.size(); ++i)
      if (mirror_arm) {
        bones[i].tmpl = moved(bones[i].tmpl, mirror());
        fit_tmpl[i] = moved(fit_tmpl[i], mirror());
      }
    if (affine.empty()) {
      affine.resize(bones.size());
      parallel_tasks(bones.size(), [&](std::size_t i) { affine[i] = mesh::register_affine(fit_tmpl[i], fit_patient[i]); });
    }
    // A bone out of proportion is another bone: it fails here, before the deformation stages
    // (the slow ones) try to make one bone of another.
    std::string out_of_proportion;
    for (std::size_t i = 0; i < bones.size(); ++i) {
      const double a = anisotropy(affine[i]);
      if (a > o.max_anisotropy)
        out_of_proportion += (out_of_proportion.empty() ? "" : "; ") + bones[i].spec->name + " (" + bones[i].input + "): the affine map stretches the template " +
                             fixed_text(a, 2) + " times more along one axis than another (bound " + number_text(o.max_anisotropy) + ")";
      bones_json[bones[i].spec->name] = {{"mesh", bones[i].input},
                                         {"axis_scales", {round_to(affine[i].axis_scales.x(), 6), round_to(affine[i].axis_scales.y(), 6), round_to(affine[i].axis_scales.z(), 6)}},
                                         {"anisotropy", round_to(a, 6)},
                                         {"fits", a <= o.max_anisotropy}};
    }
    if (!out_of_proportion.empty()) fail(out_of_proportion + " (after the affine stage; the deformation stages were not run)");
    parallel_tasks(bones.size(), [&](std::size_t i) { bones[i].reg = mesh::refine_registration(fit_tmpl[i], fit_patient[i], std::move(affine[i])); });
  }
  for (std::size_t i = 0; i < bones.size(); ++i) {
    Bone& b = bones[i];
    b.X_WB_template = mirror_arm ? mirrored(b.spec->X_WB) : b.spec->X_WB;
    b.input_from_body = b.reg.rigid();
    const Eigen::Isometry3d body_from_input = b.input_from_body.inverse();
    b.body = moved(b.patient, body_from_input.linear(), body_from_input.translation());
    b.scale = std::cbrt(std::abs(b.reg.linear.determinant()));
    b.volume_ratio = std::abs(mesh::signed_volume(b.patient) / mesh::signed_volume(b.tmpl));
    // (Proportions were checked after the affine stage, above.)
    const bool fits = b.reg.p95_m() <= o.max_p95_mm * kMm && b.reg.max_m() <= o.max_distance_mm * kMm && b.reg.min_jacobian > 0.0;
    bones_json[b.spec->name] = {{"mesh", b.input},
                                {"faces", b.patient.num_faces()},
                                {"registered_faces", {{"template", fit_tmpl[i].num_faces()}, {"patient", fit_patient[i].num_faces()}}},
                                {"scale", round_to(b.scale, 6)},
                                {"similarity_scale", round_to(b.reg.scale, 6)},
                                {"axis_scales", {round_to(b.reg.axis_scales.x(), 6), round_to(b.reg.axis_scales.y(), 6), round_to(b.reg.axis_scales.z(), 6)}},
                                {"anisotropy", round_to(anisotropy(b.reg), 6)},
                                {"volume_ratio", round_to(b.volume_ratio, 6)},
                                {"residuals_mm", {{"template_to_patient", residuals_json(b.reg.template_to_patient)},
                                                  {"patient_to_template", residuals_json(b.reg.patient_to_template)},
                                                  {"similarity_rms", round_to(b.reg.similarity_rms_m / kMm, 4)}}},
                                {"min_jacobian", round_to(b.reg.min_jacobian, 6)},
                                {"iterations", b.reg.iterations},
                                {"body_frame_in_input", isometry_json(b.input_from_body)},
                                {"fits", fits}};
    if (!fits)
      failures += (failures.empty() ? "" : "; ") + b.spec->name + " (" + b.input + "): p95 " + fixed_text(b.reg.p95_m() / kMm, 3) + " mm (bound " +
                  number_text(o.max_p95_mm) + "), largest " + fixed_text(b.reg.max_m() / kMm, 3) + " mm (bound " + number_text(o.max_distance_mm) +
                  ")" + (b.reg.min_jacobian > 0.0 ? "" : ", and the deformation folds the surface over");
  }
  report["bones"] = bones_json;
  if (!failures.empty()) fail(failures);

  // Place the bones: the fixed ones where the template has them, each moving one on those before it.
  {
    auto step = progress.step("place");
    std::vector<Bone*> placed;
    for (Bone& b : bones)
      if (b.spec->fixed) {
        b.X_WB = b.X_WB_template;
        placed.push_back(&b);
      }
    for (Bone& b : bones)
      if (!b.spec->fixed) {
        seat(b, placed, mirror_arm);
        placed.push_back(&b);
        bones_json[b.spec->name]["seat"] = {{"on", b.seated_on}, {"points", b.seat_points}, {"rms_mm", round_to(b.seat_rms_m / kMm, 4)},
                                            {"gap_rms_mm", {{"carried", round_to(b.seat_start_gap_rms_m / kMm, 4)}, {"seated", round_to(b.seat_gap_rms_m / kMm, 4)}}},
                                            {"position_mm", mm3(b.X_WB.translation())}};
      }
  }

  // Everything the spec places on a bone, carried.
  Carrier carrier{bones, mirror_arm};
  std::vector<std::string> refitted;  // moving bones whose given cartilage axis is refitted
  const std::filesystem::path out_path(o.out);
  const std::string stem = out_path.stem().string();
  std::vector<std::pair<std::filesystem::path, TriMesh>> meshes;
  {
    auto step = progress.step("carry");
    if (root["name"]) root["name"] = root["name"].as<std::string>() + " adapted to " + stem;
    root["side"] = patient_side;
    for (YAML::Node bn : root["bones"]) {
      Bone& b = carrier.bone(bn["name"].as<std::string>(), o.template_spec);
      const std::string at = "bones." + b.spec->name;
      const std::string file = stem + "." + b.spec->name + ".stl";
      meshes.emplace_back(out_path.parent_path() / file, b.body);
      bn["mesh"] = file;
      bn.remove("units");
      if (!b.spec->fixed || mirror_arm) set_pose(bn, b.X_WB);
      if (bn["mass_kg"]) bn["mass_kg"] = fixed_text(bn["mass_kg"].as<double>() * b.volume_ratio, 4);
      if (bn["landmarks_mm"]) {
        std::vector<std::string> names;
        for (const auto& lm : bn["landmarks_mm"]) names.push_back(lm.first.as<std::string>());
        for (const std::string& name : names)
          bn["landmarks_mm"][name] = yaml_mm(carrier.carry(b, yaml_vec(bn["landmarks_mm"][name]), at + ".landmarks_mm." + name));
      }
      for (const char* key : {"articular_mm", "shaft_mm"})
        if (bn[key]) {
          int k = 0;
          for (YAML::Node region : bn[key]) {
            region["centre_mm"] = yaml_mm(carrier.carry(b, yaml_vec(region["centre_mm"]), at + "." + key + "[" + std::to_string(k++) + "]"));
            region["radius_mm"] = fixed_text(region["radius_mm"].as<double>() * b.scale, 3);
          }
        }
    }
    Bone& proximal = carrier.bone(spec.anatomy.roles.proximal, o.template_spec);
    // A shaped cartilage's axis given in the spec is the template's trochlea's: the patient's is
    // fitted to its own bones when the joint is built (carried with the humerus, the sample's
    // axis shapes 1.6 % of patient2's ulnar articular area against 13 % fitted).
    for (YAML::Node bn : root["bones"])
      if (bn["conforming_cartilage"] && bn["conforming_cartilage"]["axis"] && bn["conforming_cartilage"]["axis"].IsMap()) {
        bn["conforming_cartilage"]["axis"] = "fit";
        refitted.push_back(bn["name"].as<std::string>());
        bones_json[refitted.back()]["conforming_cartilage_axis"] = "fit: the template's given axis is replaced by one fitted to the patient's bones when the joint is built";
      }
    if (root["joint"] && root["joint"]["centre_mm"]) root["joint"]["centre_mm"] = yaml_mm(carrier.carry(proximal, yaml_vec(root["joint"]["centre_mm"]), "joint.centre_mm"));
    auto world = [&](Bone& b, const Eigen::Vector3d& p_B) { return b.X_WB * p_B; };
    for (const char* list : {"ligaments", "muscles"})
      if (root[list])
        for (YAML::Node t : root[list]) {
          const std::string at = std::string(list) + "." + t["name"].as<std::string>();
          auto point = [&](YAML::Node pt, const std::string& key, Eigen::Vector3d* template_W, Eigen::Vector3d* patient_W) {
            Bone& b = carrier.bone(pt["bone"].as<std::string>(), o.template_spec + ": " + key);
            const Eigen::Vector3d p = yaml_vec(pt["point_mm"]);
            const Eigen::Vector3d c = carrier.carry(b, p, key);
            pt["point_mm"] = yaml_mm(c);
            if (template_W) *template_W = b.spec->X_WB * p;
            if (patient_W) *patient_W = world(b, c);
          };
          Eigen::Vector3d a0, a1, b0, b1;
          point(t["origin"], at + ".origin", &a0, &a1);
          point(t["insertion"], at + ".insertion", &b0, &b1);
          if (t["via"]) {
            int k = 0;
            for (YAML::Node v : t["via"]) point(v, at + ".via[" + std::to_string(k++) + "]", nullptr, nullptr);
          }
          if (t["slack_length_mm"])  // scaled with the straight distance between the attachments at the initial pose
            t["slack_length_mm"] = fixed_text(t["slack_length_mm"].as<double>() * (b1 - a1).norm() / (b0 - a0).norm(), 3);
        }
    if (root["bulk"])
      for (YAML::Node c : root["bulk"]) {
        const std::string at = "bulk." + c["name"].as<std::string>();
        for (const char* key : {"from_mm", "to_mm"}) {
          const Eigen::Vector3d w = yaml_vec(c[key]);
          const Eigen::Vector3d in_P = proximal.spec->X_WB.inverse() * w;
          c[key] = yaml_mm(proximal.X_WB * carrier.carry(proximal, in_P, at + "." + key));
        }
        c["radius_mm"] = fixed_text(c["radius_mm"].as<double>() * proximal.scale, 3);
      }
    for (Bone& b : bones) bones_json[b.spec->name]["points"] = b.points;
  }

  std::ostringstream text;
  text << "# " << spec.name << " carried onto the bones of " << stem << " by arthro joint adapt " << kVersion << " from " << o.template_spec
       << "\n# (registration residuals, scales and how far each point moved: the adapt report). Coordinates in mm, each bone's body frame.\n";
  YAML::Emitter emitter;
  emitter << root;
  text << emitter.c_str() << "\n";
  // The spec written must read back as a joint spec.
  load_joint_spec_text(text.str(), o.out, out_path.parent_path());
  {
    auto step = progress.step("write");
    for (const auto& [path, m] : meshes) {
      mesh::MeshWriteOptions w;
      w.header = "arthro joint adapt";
      mesh::write_mesh(path, m, w);
    }
    write_file_atomic(o.out, text.str());
  }
  report["ok"] = true;
  report["output"] = {{"spec", o.out}};
  for (const auto& [path, m] : meshes) report["output"]["meshes"].push_back(path.string());
  report["bones"] = bones_json;
  add_steps(report, progress);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  if (verbosity != Verbosity::quiet && o.json_path != "-") {
    for (const Bone& b : bones)
      std::fprintf(stderr, "%s: scale %.3f, residuals mean %.3f / p95 %.3f / max %.3f mm, %zu points carried%s\n", b.spec->name.c_str(), b.scale,
                   b.reg.template_to_patient.mean_m / kMm, b.reg.p95_m() / kMm, b.reg.max_m() / kMm, b.points.size(),
                   b.spec->fixed ? "" : (", seated on " + b.seated_on + ": gaps " + fixed_text(b.seat_gap_rms_m / kMm, 3) + " mm RMS from the template's").c_str());
    for (const std::string& name : refitted)
      std::fprintf(stderr, "%s: the template's conforming_cartilage.axis replaced by axis: fit (fitted to the patient's bones when the joint is built)\n", name.c_str());
    std::fprintf(stderr, "%s arm%s: %s\n", patient_side.c_str(), mirror_arm ? " (template mirrored)" : "", o.out.c_str());
  }
  return 0;
}

}  // namespace arthro::pipeline
