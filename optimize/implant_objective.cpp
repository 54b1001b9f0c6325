#include "optimize/implant_objective.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/error.h"
#include "mesh/mesh_io.h"
#include "mesh/signed_distance.h"
#include "sim/joint_analysis.h"
#include "sim/protocol.h"

namespace arthro::optimize {

namespace {

constexpr double kDeg = M_PI / 180.0;

// How far the box the bone is split along reaches beyond the start implant and its resection:
// the parameters' usual excursions (a few millimetres of axis offset, some degrees of tilt)
// stay inside it.
constexpr double kRegionMarginM = 8e-3;

// Whether the family makes an implant of these values (otherwise the evaluations report why).
bool start_is_valid(const mesh::implant::Family& family, const std::vector<double>& values) {
  try {
    family.check(values);
    return true;
  } catch (const InputError&) {
    return false;
  }
}

// Linear interpolation of a path sampled at increasing `t`.
template <typename T>
T interpolate(const std::vector<double>& t, const std::vector<T>& y, double at) {
  const auto it = std::upper_bound(t.begin(), t.end(), at);
  if (it == t.begin()) return y.front();
  if (it == t.end()) return y.back();
  const std::size_t i = static_cast<std::size_t>(it - t.begin());
  const double s = (at - t[i - 1]) / (t[i] - t[i - 1]);
  return y[i - 1] + s * (y[i] - y[i - 1]);
}

// The flexion two curves sampled at increasing angles share, less `trim_rad` at each end;
// ProcessError naming `what` when a curve has fewer than two samples or less than
// `min_overlap_rad` is left.
std::pair<double, double> shared_flexion(const std::vector<double>& fa, const std::vector<double>& fb, double min_overlap_rad, double trim_rad,
                                         const std::string& what) {
  if (fa.size() < 2 || fb.size() < 2) throw ProcessError("the " + what + " have fewer than two samples");
  const double lo = std::max(fa.front(), fb.front()) + trim_rad, hi = std::min(fa.back(), fb.back()) - trim_rad;
  if (!(hi - lo >= min_overlap_rad))
    throw ProcessError("the " + what + " share " + std::to_string(std::max(0.0, hi - lo) / kDeg) + " deg of flexion, less than " +
                       std::to_string(min_overlap_rad / kDeg));
  return {lo, hi};
}

// Mean one-sided laxity at a flexion angle from a laxity curve.
double laxity_at(const sim::LaxityCurve& c, double flexion) {
  if (c.flexion.empty() || flexion < c.flexion.front() || flexion > c.flexion.back()) return std::numeric_limits<double>::quiet_NaN();
  return (interpolate(c.flexion, c.valgus_rad, flexion) - interpolate(c.flexion, c.varus_rad, flexion)) / 2;
}

}  // namespace

JointMeasure measure_joint(const sim::JointSpec& spec_in, double laxity_load_N, Progress& progress, double cor_window_rad, JointRecording* recording) {
  sim::JointSpec spec = spec_in;
  const bool laxity = laxity_load_N > 0;
  if (laxity) spec.laxity.loads_N = {laxity_load_N};
  const sim::Joint joint = sim::build_joint(spec, progress);
  const sim::Protocol protocol = laxity ? sim::Protocol::laxity : sim::Protocol::flexion_passive;
  const std::vector<sim::Run> runs = sim::run_protocol(joint, protocol, progress);
  JointMeasure m = measure_runs(joint, protocol, runs, cor_window_rad);
  if (recording) *recording = {sim::joint_meta(joint, protocol), runs};
  return m;
}

JointMeasure measure_runs(const sim::Joint& joint, sim::Protocol protocol, const std::vector<sim::Run>& runs, double cor_window_rad) {
  const bool laxity = protocol == sim::Protocol::laxity;
  sim::AnalysisOptions options;
  options.cor.window_rad = cor_window_rad;
  const sim::JointMeta meta = sim::joint_meta(joint, protocol);
  const sim::JointReport report = sim::analyze_joint(meta, runs, options);

  // The COR path: finite helical axes at every whole degree of the flexing branch, between poses
  // interpolated at exact angles, so that it is a continuous function of the motion (the
  // analysis' own helical axes pair recorded frames a window apart, and which frames pair up
  // jumps when the flexion shifts a little).
  JointMeasure m;
  const auto ref = std::find_if(runs.begin(), runs.end(), [&](const sim::Run& r) { return r.name == report.reference_run; });
  if (ref == runs.end()) throw ProcessError("the joint's runs have no unloaded sweep to measure");
  const sim::Run smooth = sim::smoothed(meta, *ref, options.smoothing_s);
  const sim::RunAngles angles = sim::run_angles(meta, smooth);
  std::vector<double> flexion;
  std::vector<Eigen::Isometry3d> X_AD;
  for (const std::size_t i : angles.flexing) {
    const auto& bodies = smooth.recording.frames[i].bodies;
    const Eigen::Isometry3d X_WA = bodies[static_cast<std::size_t>(meta.proximal)].X_WB * meta.X_PA;
    X_AD.push_back(X_WA.inverse() * bodies[static_cast<std::size_t>(meta.distal)].X_WB);
    flexion.push_back(angles.flexion[i]);
  }
  std::vector<double> grid;
  if (!flexion.empty()) {
    const auto [lo, hi] = std::minmax_element(flexion.begin(), flexion.end());
    for (double g = std::ceil((*lo + 0.5 * cor_window_rad) / kDeg) * kDeg; g <= *hi - 0.5 * cor_window_rad; g += kDeg) grid.push_back(g);
  }
  const sim::analysis::CorPath helical = sim::analysis::cor_helical_axis_at(flexion, X_AD, grid, cor_window_rad);
  if (helical.points.size() < 2) throw ProcessError("the joint's COR path has fewer than two points");
  for (const auto& p : helical.points) {
    m.cor_flexion_rad.push_back(p.flexion);
    m.cor_A.push_back(p.p_A);
  }
  m.extension_rad = report.rom.extension_rad;
  m.flexion_rad = report.rom.flexion_rad;
  m.valgus_range_rad = report.valgus_range_rad;
  if (laxity && !report.laxity.empty()) {
    m.laxity_30_rad = laxity_at(report.laxity.front(), 30 * kDeg);
    m.laxity_90_rad = report.laxity.front().at_rad;
  }
  for (const sim::Run& run : runs) {
    for (const sim::State& s : run.recording.frames) {
      double sum = 0;
      for (const auto& c : s.body_contacts) sum += c.force_N;
      m.peak_contact_force_N = std::max(m.peak_contact_force_N, sum);
    }
    if (!run.recording.frames.empty()) m.simulated_s += run.recording.frames.back().time_s;
  }
  m.max_penetration_m = report.max_penetration_m;
  for (const auto& t : joint.model.tissues) m.slack_length_m.push_back(t.slack_length_m);
  if (const auto it = report.angles.find(report.reference_run); it != report.angles.end())
    for (std::size_t f : it->second.flexing) {
      m.valgus_flexion_rad.push_back(it->second.flexion[f]);
      m.valgus_rad.push_back(it->second.valgus[f]);
    }
  for (const auto& c : report.moment_arms) m.moment_arms.push_back({c.muscle, c.flexion, c.excursion_m});

  // The distal bone's track at every whole degree of the flexing branch. (Not the radius': on
  // the sample it rests on either of two branches, 18 deg apart, and which one flips between
  // implants far apart — docs/optimize.md, "Tracking".)
  m.centre_A = meta.X_PA.inverse() * joint.p_P_centre;
  JointMeasure::Track track{meta.bodies[static_cast<std::size_t>(meta.distal)], {}};
  if (!flexion.empty()) {
    const auto [lo, hi] = std::minmax_element(flexion.begin(), flexion.end());
    for (double g = std::ceil(*lo / kDeg) * kDeg; g <= *hi; g += kDeg) {
      Eigen::Isometry3d X;
      if (!sim::analysis::pose_at(flexion, X_AD, g, X)) throw ProcessError("the flexing branch does not bracket " + std::to_string(g / kDeg) + " deg");
      m.track_flexion_rad.push_back(g);
      track.X_AB.push_back(X);
    }
  }
  m.tracks.push_back(std::move(track));
  return m;
}

double cor_path_rms(const std::vector<double>& fa, const std::vector<Eigen::Vector3d>& pa, const std::vector<double>& fb,
                    const std::vector<Eigen::Vector3d>& pb, double step_rad, double min_overlap_rad, double trim_rad) {
  const auto [lo, hi] = shared_flexion(fa, fb, min_overlap_rad, trim_rad, "COR paths");
  double sum = 0;
  int n = 0;
  for (double f = lo; f <= hi + 1e-12; f += step_rad, ++n) sum += (interpolate(fa, pa, f) - interpolate(fb, pb, f)).squaredNorm();
  return std::sqrt(sum / n);
}

namespace {

// The tracked bones' differences at the flexion angles `at` (each within `reference`'s track): per
// bone and angle, the position of the bone point that sits at the joint centre in `reference`'s
// first tracked pose, `reference` minus `other` [m], and the turn from `reference`'s orientation to
// `other`'s as a rotation vector and as an angle [rad]. `other` is held at the ends of its own
// track.
struct TrackDifferences {
  std::vector<Eigen::Vector3d> position_m, turn_rad;
  std::vector<double> angle_rad;
};
TrackDifferences track_differences(const JointMeasure& reference, const JointMeasure& other, const std::vector<double>& at) {
  const std::vector<double>& fa = reference.track_flexion_rad;
  const std::vector<double>& fb = other.track_flexion_rad;
  TrackDifferences out;
  for (const JointMeasure::Track& a : reference.tracks) {
    const auto b = std::find_if(other.tracks.begin(), other.tracks.end(), [&](const JointMeasure::Track& t) { return t.bone == a.bone; });
    if (b == other.tracks.end() || fb.empty()) throw ProcessError("the joint has no track of the bone '" + a.bone + "'");
    const Eigen::Vector3d p_B = a.X_AB.front().inverse() * reference.centre_A;
    for (const double f : at) {
      Eigen::Isometry3d Xa, Xb;
      if (!sim::analysis::pose_at(fa, a.X_AB, f, Xa) || !sim::analysis::pose_at(fb, b->X_AB, std::clamp(f, fb.front(), fb.back()), Xb))
        throw ProcessError("bone track of '" + a.bone + "' without a pose at " + std::to_string(f / kDeg) + " deg");
      out.position_m.push_back(Xa * p_B - Xb * p_B);
      const Eigen::AngleAxisd turn(Xa.linear().transpose() * Xb.linear());
      out.turn_rad.push_back(turn.axis() * turn.angle());
      out.angle_rad.push_back(turn.angle());
    }
  }
  return out;
}

}  // namespace

TrackingRms tracking_rms(const JointMeasure& reference, const JointMeasure& other, double step_rad, double min_overlap_rad, double trim_rad) {
  const auto [lo, hi] = shared_flexion(reference.track_flexion_rad, other.track_flexion_rad, min_overlap_rad, trim_rad, "bone tracks");
  std::vector<double> at;
  for (double f = lo; f <= hi + 1e-12; f += step_rad) at.push_back(std::min(f, hi));
  const TrackDifferences d = track_differences(reference, other, at);
  if (d.position_m.empty()) return {};
  double position = 0, angle = 0;
  for (std::size_t i = 0; i < d.position_m.size(); ++i) {
    position += d.position_m[i].squaredNorm();
    angle += std::pow(d.angle_rad[i], 2);
  }
  const double n = static_cast<double>(d.position_m.size());
  return {std::sqrt(position / n), std::sqrt(angle / n)};
}

ImplantObjective::ImplantObjective(const sim::JointSpec& native, const mesh::implant::Placement& placement, const ObjectiveSettings& settings,
                                   const Targets& targets, const std::vector<double>& fixed_values)
    : native_(native), placement_(placement), settings_(settings), targets_(targets), fixed_(fixed_values) {
  family_ = &mesh::implant::family(settings.family);
  const auto params = family_->parameters();
  if (fixed_.size() != params.size())
    throw InputError("implant objective: " + std::to_string(fixed_.size()) + " values for the " + std::to_string(params.size()) + " parameters of " + family_->name());
  if (settings.free.empty()) {
    free_.resize(params.size());
    std::iota(free_.begin(), free_.end(), 0);
  } else {
    for (const std::string& name : settings.free) {
      const int i = mesh::implant::parameter_index(*family_, name);
      if (i < 0) throw InputError("optimize.free: '" + name + "' is not a parameter of " + family_->name());
      if (std::find(free_.begin(), free_.end(), i) != free_.end()) throw InputError("optimize.free: '" + name + "' is listed twice");
      free_.push_back(i);
    }
  }
  for (const auto& [name, range] : settings.bounds) {
    const int i = mesh::implant::parameter_index(*family_, name);
    if (i < 0) throw InputError("implant.bounds: '" + name + "' is not a parameter of " + family_->name());
    const auto& p = params[static_cast<std::size_t>(i)];
    if (!(range.first < range.second && range.first >= p.lower && range.second <= p.upper))
      throw InputError("implant.bounds." + name + ": [" + std::to_string(range.first) + ", " + std::to_string(range.second) +
                       "] must be increasing and inside the family's [" + std::to_string(p.lower) + ", " + std::to_string(p.upper) + "]");
  }
  const std::string bone = settings.bone.empty() ? native.anatomy.roles.proximal : settings.bone;
  for (std::size_t b = 0; b < native.anatomy.bones.size(); ++b)
    if (native.anatomy.bones[b].name == bone) bone_ = static_cast<int>(b);
  if (bone_ < 0) throw InputError("implant objective: no bone called '" + bone + "' in the joint");
  const sim::BoneSpec& bs = native.anatomy.bones[static_cast<std::size_t>(bone_)];
  bone_mesh_ = bs.mesh ? bs.mesh : std::make_shared<const TriMesh>(mesh::read_mesh(bs.mesh_file, bs.units));
  // Every evaluation resects and joins only the bone near the implant: the box around the
  // start's resection and implant, kRegionMarginM wider on every side (an implant that moves
  // past it is installed on the whole bone, the same surface).
  if (start_is_valid(*family_, fixed_)) {
    mesh::implant::MakeOptions mo;
    mo.edge_m = settings_.edge_m;
    const mesh::implant::Region region = mesh::implant::reach(*family_, fixed_, placement_, mo, kRegionMarginM);
    try {
      installer_ = std::make_shared<const mesh::implant::RegionInstaller>(bone_mesh_, bs.name, region.lo_B, region.hi_B);
      region_ = installer_->region_problem().empty()
                    ? "split: " + std::to_string(installer_->inside_faces()) + " faces inside a box " + std::to_string(static_cast<int>(kRegionMarginM * 1e3)) +
                          " mm past the start implant, of the bone's " + std::to_string(bone_mesh_->num_faces())
                    : "whole bone: " + installer_->region_problem();
    } catch (const ProcessError& e) {
      // Not a closed solid (or the box misses it): every evaluation installs on the whole bone
      // and fails with the reason there, as without the split.
      region_ = std::string("whole bone: ") + e.what();
    }
  } else {
    region_ = "whole bone: the start values are not a valid implant";
  }
  // The other bones are the same in every evaluation: read, decimated and their cartilage
  // shaped (against the native bones: an implant does not reshape the patient's cartilage) once,
  // here.
  sim::CartilageAxis cartilage_axis;
  const std::vector<sim::BoneSurfaces> surfaces = sim::joint_surfaces(native_, nullptr, &cartilage_axis);
  // Attachments on the flexion axis (PointSpec::on_axis) stay where the native joint put them,
  // on the bone: the implanted joint's axis is the implant's.
  sim::place_on_axis(native_, cartilage_axis.axis);
  for (std::size_t b = 0; b < native_.anatomy.bones.size(); ++b) {
    if (static_cast<int>(b) == bone_) continue;
    sim::BoneSpec& other = native_.anatomy.bones[b];
    other.mesh = surfaces[b].surface;
    other.contact_mesh = surfaces[b].contact;
    // ... and their signed distances and distance fields, with the bricks any evaluation has
    // computed, kept for the next (on every thread).
    other.derived = std::make_shared<const sim::BoneDerived>(surfaces[b], sim::surfaces_model(native_));
  }
  // The moving bones' vertices within 40 mm of the joint centre, for seating: of their meshes,
  // or where their cartilage is shaped, of the contact meshes that carry it (a bone built up
  // under it, fill_bone_mm, is bone to the interpenetration check).
  const Eigen::Isometry3d X_WP = bs.X_WB;
  std::vector<Eigen::Vector3d> near;
  for (std::size_t b = 0; b < native.anatomy.bones.size(); ++b) {
    const sim::BoneSpec& other = native.anatomy.bones[b];
    if (other.fixed) continue;
    const TriMesh m = other.conforming.enabled ? *surfaces[b].contact : other.mesh ? *other.mesh : mesh::read_mesh(other.mesh_file, other.units);
    for (Eigen::Index v = 0; v < m.num_vertices(); ++v) {
      const Eigen::Vector3d p_P = X_WP.inverse() * (other.X_WB * Eigen::Vector3d(m.V.row(v).transpose()));
      if ((p_P - placement.p_BI).norm() < 0.04) near.push_back(p_P);
    }
  }
  moving_points_P_.resize(static_cast<Eigen::Index>(near.size()), 3);
  for (std::size_t i = 0; i < near.size(); ++i) moving_points_P_.row(static_cast<Eigen::Index>(i)) = near[i].transpose();
  if (targets.native.slack_length_m.size() != native.anatomy.tissues.size())
    throw InputError("implant objective: the native measure has " + std::to_string(targets.native.slack_length_m.size()) + " slack lengths for " +
                     std::to_string(native.anatomy.tissues.size()) + " tissues");
  if (!settings.explicit_rom_rad.empty() && settings.explicit_rom_rad.size() != 2)
    throw InputError("implant objective: a ROM target is {extension, flexion}");
}

ImplantObjective::Installs ImplantObjective::installs() const {
  return {tally_->in_region.load(), tally_->whole_bone.load(), region_};
}

std::vector<double> ImplantObjective::values(const std::vector<double>& x) const {
  if (x.size() != free_.size()) throw InputError("implant objective: " + std::to_string(x.size()) + " values for " + std::to_string(free_.size()) + " free parameters");
  std::vector<double> v = fixed_;
  for (std::size_t j = 0; j < free_.size(); ++j) v[static_cast<std::size_t>(free_[j])] = x[j];
  return v;
}

ImplantObjective::Box ImplantObjective::bounds() const {
  const auto params = family_->parameters();
  Box box;
  for (int i : free_) {
    const auto& p = params[static_cast<std::size_t>(i)];
    const auto it = settings_.bounds.find(p.name);
    const bool narrowed = it != settings_.bounds.end();
    box.lower.push_back(narrowed ? it->second.first : p.lower);
    box.upper.push_back(narrowed ? it->second.second : p.upper);
  }
  return box;
}

std::vector<double> ImplantObjective::start() const {
  std::vector<double> out;
  for (int i : free_) out.push_back(fixed_[static_cast<std::size_t>(i)]);
  return out;
}

sim::JointSpec ImplantObjective::implanted_spec(const std::vector<double>& v, mesh::implant::Installation* installation, double* seat_m) const {
  mesh::implant::MakeOptions mo;
  mo.edge_m = settings_.edge_m;
  sim::JointSpec spec = native_;
  sim::BoneSpec& bs = spec.anatomy.bones[static_cast<std::size_t>(bone_)];
  mesh::implant::Installation inst =
      installer_ ? installer_->install(*family_, v, placement_, mo) : mesh::implant::install(*bone_mesh_, bs.name, *family_, v, placement_, mo);
  ++(inst.in_region ? tally_->in_region : tally_->whole_bone);
  bs.mesh = std::make_shared<const TriMesh>(inst.bone);
  // The implanted bone's surfaces as the joint's build makes them, and one search tree for the
  // seat below, the interpenetration check and the contact's distance field.
  const sim::BoneSurfaces surfaces = sim::bone_surfaces(bs, sim::surfaces_model(spec));
  bs.mesh = surfaces.surface;
  bs.contact_mesh = surfaces.contact;
  bs.derived = std::make_shared<const sim::BoneDerived>(surfaces, sim::surfaces_model(spec));
  for (std::size_t t = 0; t < spec.anatomy.tissues.size(); ++t) spec.anatomy.tissues[t].slack_length_m = targets_.native.slack_length_m[t];

  // Seat the forearm: where the implant overlaps the moving bones, push them out together,
  // each step along the overlap-weighted mean direction away from the flexion axis (the
  // articular surface's normal) by the deepest overlap, until the clearance holds.
  // The equilibrium model only starts from this pose (its settling finds the joint's rest
  // wherever it starts; its cartilage may start compressed): there a clearance that cannot be
  // reached is no failure as long as the bone surfaces do not cross, and the best seat is kept.
  const Eigen::Vector3d axis = placement_.A_BI.col(0).normalized(), on_axis = placement_.p_BI;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero(), best_shift = shift;
  double best_deepest = std::numeric_limits<double>::infinity();
  const mesh::SignedDistance& implanted = *bs.derived->surface_distance();
  // A point's distance at the shift it was last measured at bounds it now (the distance is
  // 1-Lipschitz): a point that cannot be within the clearance is not measured again.
  const auto n_points = static_cast<std::size_t>(moving_points_P_.rows());
  std::vector<double> d(n_points, 0.0);
  std::vector<Eigen::Vector3d> measured_at(n_points);
  std::vector<bool> fresh(n_points, true);
  for (int iteration = 0;; ++iteration) {
    std::vector<Eigen::Index> ask;
    for (std::size_t k = 0; k < n_points; ++k) {
      fresh[k] = iteration == 0 || d[k] - (shift - measured_at[k]).norm() <= settings_.seat_clearance_m;
      if (fresh[k]) ask.push_back(static_cast<Eigen::Index>(k));
    }
    Eigen::MatrixX3d asked(static_cast<Eigen::Index>(ask.size()), 3);
    for (std::size_t i = 0; i < ask.size(); ++i) asked.row(static_cast<Eigen::Index>(i)) = moving_points_P_.row(ask[i]) + shift.transpose();
    const std::vector<double> values = implanted.values(asked);
    for (std::size_t i = 0; i < ask.size(); ++i) {
      d[static_cast<std::size_t>(ask[i])] = values[i];
      measured_at[static_cast<std::size_t>(ask[i])] = shift;
    }
    Eigen::Vector3d push = Eigen::Vector3d::Zero();
    double deepest = 0.0;
    for (std::size_t k = 0; k < n_points; ++k) {
      if (!fresh[k]) continue;  // farther than the clearance
      const double overlap = settings_.seat_clearance_m - d[k];
      if (overlap <= 0) continue;
      Eigen::Vector3d radial = moving_points_P_.row(static_cast<Eigen::Index>(k)).transpose() + shift - on_axis;
      radial -= radial.dot(axis) * axis;
      if (radial.norm() > 1e-9) push += overlap * radial.normalized();
      deepest = std::max(deepest, overlap);
    }
    if (deepest == 0.0) break;
    if (deepest < best_deepest && shift.norm() <= settings_.max_seat_m) best_deepest = deepest, best_shift = shift;
    if (iteration == 40 || !(push.norm() > 1e-12) || shift.norm() > settings_.max_seat_m) {
      if (native_.model == sim::JointModel::equilibrium && best_deepest < settings_.seat_clearance_m) {
        shift = best_shift;
        break;
      }
      throw ProcessError("the implant overlaps the forearm bones by " + std::to_string(deepest * 1e3) + " mm and they cannot be seated within " +
                         std::to_string(settings_.max_seat_m * 1e3) + " mm (max_seat_mm)");
    }
    shift += std::max(deepest, 2e-5) * push.normalized();
  }
  const double seat = shift.norm();
  if (seat > 0) {
    const Eigen::Vector3d shift_W = bs.X_WB.linear() * shift;
    for (sim::BoneSpec& other : spec.anatomy.bones)
      if (!other.fixed) other.X_WB.pretranslate(shift_W);
  }
  if (seat_m) *seat_m = seat;
  if (installation) *installation = std::move(inst);
  return spec;
}

JointMeasure ImplantObjective::measure(const std::vector<double>& v, double* seat_m) const {
  Progress quiet;
  const double laxity_load = settings_.weights.laxity_per_deg > 0 || settings_.measure_laxity ? settings_.laxity_load_N : 0.0;
  return measure_joint(implanted_spec(v, nullptr, seat_m), laxity_load, quiet, settings_.cor_window_rad);
}

std::map<std::string, double> ImplantObjective::terms(const JointMeasure& m) const {
  const JointMeasure& n = targets_.native;
  std::map<std::string, double> t;
  t["cor_rms_mm"] = cor_path_rms(n.cor_flexion_rad, n.cor_A, m.cor_flexion_rad, m.cor_A, settings_.cor_step_rad, settings_.min_overlap_rad,
                                   settings_.cor_trim_rad) * 1e3;
  const double ext_target = settings_.explicit_rom_rad.empty() ? n.extension_rad : settings_.explicit_rom_rad[0];
  const double flex_target = settings_.explicit_rom_rad.empty() ? n.flexion_rad : settings_.explicit_rom_rad[1];
  t["rom_deficit_deg"] = (std::max(0.0, flex_target - m.flexion_rad) + std::max(0.0, m.extension_rad - ext_target)) / kDeg;
  double laxity_excess = 0.0;
  if (std::isfinite(m.laxity_90_rad))
    laxity_excess = std::max({0.0, settings_.laxity_low_rad - m.laxity_90_rad, m.laxity_90_rad - settings_.laxity_high_rad}) / kDeg;
  t["laxity_excess_deg"] = laxity_excess;
  t["penetration_excess_mm"] = std::max(0.0, m.max_penetration_m - settings_.penetration_allowance_m) * 1e3;
  const CostWeights& w = settings_.weights;
  if (!n.tracks.empty()) {
    const TrackingRms tracking = tracking_rms(n, m, settings_.cor_step_rad, settings_.min_overlap_rad, settings_.cor_trim_rad);
    t["tracking_rms_mm"] = tracking.position_m * 1e3;
    t["orientation_rms_deg"] = tracking.angle_rad / kDeg;
  } else if (w.tracking_rms_per_mm > 0 || w.orientation_rms_per_deg > 0) {
    throw ProcessError("the native measure has no bone tracks for the tracking terms");
  }
  t["cost"] = w.cor_rms_per_mm * t["cor_rms_mm"] + w.rom_deficit_per_deg * t["rom_deficit_deg"] + w.laxity_per_deg * laxity_excess +
              w.penetration_per_mm * t["penetration_excess_mm"];
  if (w.tracking_rms_per_mm > 0) t["cost"] += w.tracking_rms_per_mm * t["tracking_rms_mm"];
  if (w.orientation_rms_per_deg > 0) t["cost"] += w.orientation_rms_per_deg * t["orientation_rms_deg"];
  t["extension_deg"] = m.extension_rad / kDeg;
  t["flexion_deg"] = m.flexion_rad / kDeg;
  t["valgus_range_deg"] = m.valgus_range_rad / kDeg;
  t["laxity_30_deg"] = m.laxity_30_rad / kDeg;
  t["laxity_90_deg"] = m.laxity_90_rad / kDeg;
  t["peak_contact_force_N"] = m.peak_contact_force_N;
  t["max_penetration_mm"] = m.max_penetration_m * 1e3;
  return t;
}

std::vector<double> ImplantObjective::residuals(const JointMeasure& m, const std::map<std::string, double>& t) const {
  const JointMeasure& n = targets_.native;
  const CostWeights& w = settings_.weights;
  std::vector<double> r;
  // Every step over [front + trim, back - trim] of the native curve's flexion.
  auto grid = [&](const std::vector<double>& f, const char* what) {
    if (f.size() < 2) throw ProcessError(std::string("the native ") + what + " has fewer than two samples");
    std::vector<double> g;
    for (double a = f.front() + settings_.cor_trim_rad; a <= f.back() - settings_.cor_trim_rad + 1e-12; a += settings_.cor_step_rad) g.push_back(a);
    if (g.empty()) throw ProcessError(std::string("the native ") + what + " is shorter than its trimmed ends");
    return g;
  };
  auto block = [&](double weight, const std::vector<Eigen::Vector3d>& d) {
    const double s = weight / std::sqrt(static_cast<double>(d.size()));
    for (const Eigen::Vector3d& v : d)
      for (int c = 0; c < 3; ++c) r.push_back(s * v[c]);
  };
  if (w.cor_rms_per_mm > 0) {
    if (m.cor_A.empty()) throw ProcessError("the joint's COR path is empty");
    std::vector<Eigen::Vector3d> d;
    for (double f : grid(n.cor_flexion_rad, "COR path"))
      d.push_back((interpolate(n.cor_flexion_rad, n.cor_A, f) - interpolate(m.cor_flexion_rad, m.cor_A, f)) * 1e3);
    block(w.cor_rms_per_mm, d);
  }
  if (w.tracking_rms_per_mm > 0 || w.orientation_rms_per_deg > 0) {
    if (n.tracks.empty()) throw ProcessError("the native measure has no bone tracks for the tracking terms");
    const TrackDifferences d = track_differences(n, m, grid(n.track_flexion_rad, "bone track"));
    std::vector<Eigen::Vector3d> mm, deg;
    for (const Eigen::Vector3d& v : d.position_m) mm.push_back(v * 1e3);
    for (const Eigen::Vector3d& v : d.turn_rad) deg.push_back(v / kDeg);
    if (w.tracking_rms_per_mm > 0) block(w.tracking_rms_per_mm, mm);
    if (w.orientation_rms_per_deg > 0) block(w.orientation_rms_per_deg, deg);
  }
  if (w.rom_deficit_per_deg > 0) r.push_back(w.rom_deficit_per_deg * t.at("rom_deficit_deg"));
  if (w.laxity_per_deg > 0) r.push_back(w.laxity_per_deg * t.at("laxity_excess_deg"));
  if (w.penetration_per_mm > 0) r.push_back(w.penetration_per_mm * t.at("penetration_excess_mm"));
  return r;
}

Evaluation ImplantObjective::operator()(const std::vector<double>& x) const {
  const std::vector<double> v = values(x);
  family_->check(v);
  Evaluation e;
  e.x = x;
  double seat = 0.0;
  const JointMeasure m = measure(v, &seat);
  e.terms = terms(m);
  e.residuals = residuals(m, e.terms);
  e.terms["seat_mm"] = seat * 1e3;
  e.cost = e.terms.at("cost");
  return e;
}

}  // namespace arthro::optimize
