#include "sim/joint_analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.h"

namespace arthro::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = M_PI / 180.0;

Eigen::Isometry3d X_WA_of(const JointMeta& m, const State& s) { return s.bodies[static_cast<std::size_t>(m.proximal)].X_WB * m.X_PA; }

std::vector<double> grid(double lo, double hi, double step) {
  std::vector<double> g;
  if (!(hi > lo)) return g;
  for (double x = std::ceil(lo / step) * step; x <= hi + 1e-12; x += step) g.push_back(x);
  return g;
}

// Moment about the proximal Z through A's origin of the forces tissues exert on the moving
// bones (all and each), of the soft-tissue bulks' contact on them, and of gravity on them.
struct Moments {
  double tissue = 0.0, bulk = 0.0, gravity = 0.0;
  std::vector<double> each_tissue;
};
Moments moments_at(const JointMeta& m, const State& s) {
  const Eigen::Isometry3d X_WA = X_WA_of(m, s);
  const Eigen::Vector3d o = X_WA.translation(), z = X_WA.linear().col(2);
  Moments out;
  auto moving = [&](int body) { return body >= 0 && !m.fixed[static_cast<std::size_t>(body)]; };
  auto is_bulk = [&](int body) { return body >= 0 && static_cast<std::size_t>(body) < m.bulk.size() && m.bulk[static_cast<std::size_t>(body)]; };
  for (std::size_t i = 0; i < m.tissues.size() && i < s.tissues.size(); ++i) {
    const auto& t = m.tissues[i];
    const TissueState& ts = s.tissues[i];
    double moment = 0.0;
    if (moving(t.origin.body)) {
      const Eigen::Vector3d p = s.bodies[static_cast<std::size_t>(t.origin.body)].X_WB * t.origin.p_B;
      moment += (p - o).cross(ts.f_W_origin).dot(z);
    }
    if (moving(t.insertion.body)) {
      const Eigen::Vector3d p = s.bodies[static_cast<std::size_t>(t.insertion.body)].X_WB * t.insertion.p_B;
      moment += (p - o).cross(ts.f_W_insertion).dot(z);
    }
    out.each_tissue.push_back(moment);
    out.tissue += moment;
  }
  // A contact's force_N n_W acts on body_a, its opposite on body_b.
  for (const ContactPoint& c : s.body_contacts) {
    const Eigen::Vector3d f = c.force_N * c.n_W;
    if (moving(c.body_a) && is_bulk(c.body_b)) out.bulk += (c.p_W - o).cross(f).dot(z);
    if (moving(c.body_b) && is_bulk(c.body_a)) out.bulk -= (c.p_W - o).cross(f).dot(z);
  }
  for (std::size_t b = 0; b < m.bodies.size(); ++b) {
    if (m.fixed[b]) continue;
    const Eigen::Vector3d com = s.bodies[b].X_WB * m.p_B_com[b];
    out.gravity += (com - o).cross(m.mass_kg[b] * m.gravity_W).dot(z);
  }
  return out;
}

// What stopped the joint at frame i: tissue, the bulks' contact, or bone contact (the rest of
// the static balance of servo torque, gravity, tissue and bulk), whichever resists the servo's
// push most; and the one tissue that resists most.
std::string limiter(const JointMeta& m, const Run& run, std::size_t i, RomResult::End& end) {
  const Moments mo = moments_at(m, run.recording.frames[i]);
  const double servo = run.servo_torque_Nm[i];
  end.tissue_moment_Nm = mo.tissue;
  end.bulk_moment_Nm = mo.bulk;
  end.contact_moment_Nm = -(servo + mo.tissue + mo.gravity);
  const double sign = servo >= 0 ? -1.0 : 1.0;
  for (std::size_t t = 0; t < mo.each_tissue.size(); ++t)
    if (sign * mo.each_tissue[t] > 0 && (end.tissue.empty() || sign * mo.each_tissue[t] > sign * end.largest_tissue_moment_Nm)) {
      end.tissue = m.tissues[t].name;
      end.largest_tissue_moment_Nm = mo.each_tissue[t];
    }
  const double bone = end.contact_moment_Nm - mo.bulk;
  if (sign * mo.tissue >= sign * bone && sign * mo.tissue >= sign * mo.bulk) return "tissue";
  return sign * mo.bulk > sign * bone ? "soft-tissue bulk" : "bone contact";
}

const Run* find_run(const std::vector<Run>& runs, const std::string& name) {
  for (const Run& r : runs)
    if (r.name == name) return &r;
  return nullptr;
}

}  // namespace

JointMeta joint_meta(const Joint& joint, Protocol protocol) {
  JointMeta m;
  m.joint_name = joint.spec.name;
  m.protocol = protocol_name(protocol);
  m.side = joint.spec.anatomy.roles.side;
  for (const Body& b : joint.model.bodies) {
    m.bodies.push_back(b.name);
    m.fixed.push_back(b.fixed);
    m.bulk.push_back(std::any_of(joint.spec.anatomy.bulk.begin(), joint.spec.anatomy.bulk.end(), [&](const BulkSpec& k) { return k.name == b.name; }));
    m.mass_kg.push_back(b.fixed ? 0.0 : b.mass_kg);
    m.p_B_com.push_back(b.p_B_com);
  }
  m.proximal = joint.proximal;
  m.distal = joint.distal;
  m.radius = joint.radius;
  m.X_PA = joint.X_PA;
  m.X_DF = joint.X_DF;
  m.p_D_track = joint.p_D_track;
  m.p_D_centre = joint.p_D_centre;
  m.p_R_radial_styloid = joint.p_R_radial_styloid;
  m.p_D_radial_styloid = joint.p_D_radial_styloid;
  for (const Tissue& t : joint.model.tissues) m.tissues.push_back({t.name, t.kind, t.origin, t.insertion});
  m.gravity_W = joint.model.gravity_W;
  m.max_flexion_target_rad = joint.spec.passive.max_flexion_rad;
  m.min_flexion_target_rad = joint.spec.passive.min_flexion_rad;
  return m;
}

RunAngles run_angles(const JointMeta& m, const Run& run) {
  RunAngles a;
  const auto d = static_cast<std::size_t>(m.distal);
  std::size_t first = 0;
  for (std::size_t i = 0; i < run.recording.frames.size(); ++i) {
    const State& s = run.recording.frames[i];
    if (s.bodies.size() != m.bodies.size()) throw InputError("run '" + run.name + "': frame " + std::to_string(i) + " has the wrong number of bodies");
    const Eigen::Isometry3d X_WA = X_WA_of(m, s);
    const Eigen::Isometry3d X_WF = s.bodies[d].X_WB * m.X_DF;
    const analysis::JointAngles j = analysis::joint_angles(X_WA.linear().transpose() * X_WF.linear(), m.side);
    a.time_s.push_back(s.time_s);
    // Continuous through +-180 deg (a forearm swung past straight up keeps counting).
    double flexion = j.flexion;
    if (!a.flexion.empty()) flexion += 2 * M_PI * std::round((a.flexion.back() - flexion) / (2 * M_PI));
    a.flexion.push_back(flexion);
    a.valgus.push_back(j.valgus);
    a.internal.push_back(j.internal);
    double pro = kNaN;
    if (m.radius >= 0) {
      // The radial styloid about the forearm axis, from where the ulna carried it at the start.
      pro = analysis::pronation_angle(X_WF, s.bodies[static_cast<std::size_t>(m.radius)].X_WB * m.p_R_radial_styloid, m.X_DF.inverse() * m.p_D_radial_styloid,
                                      m.side);
    }
    a.pronation.push_back(pro);
    if (s.time_s < run.settle_end_s - 1e-9) first = i + 1;
  }
  a.flexing = analysis::flexing_branch(a.flexion, std::min(first, a.flexion.empty() ? 0 : a.flexion.size() - 1));
  return a;
}

Run smoothed(const JointMeta& m, const Run& run, double window_s) {
  Run out = run;
  auto& frames = out.recording.frames;
  if (frames.size() < 3 || !(window_s > 0)) return out;
  const double dt = (frames.back().time_s - frames.front().time_s) / static_cast<double>(frames.size() - 1);
  const int half = static_cast<int>(std::lround(0.5 * window_s / dt));
  if (half < 1) return out;
  for (std::size_t b = 0; b < m.bodies.size(); ++b) {
    if (m.fixed[b]) continue;
    std::vector<Eigen::Isometry3d> X;
    for (const auto& f : frames) X.push_back(f.bodies[b].X_WB);
    X = analysis::smooth_poses(X, half);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      frames[i].bodies[b].X_WB = X[i];
      const std::size_t lo = i == 0 ? 0 : i - 1, hi = std::min(i + 1, frames.size() - 1);
      const double span = frames[hi].time_s - frames[lo].time_s;
      if (!(span > 0)) continue;
      frames[i].bodies[b].v_W_com = (X[hi] * m.p_B_com[b] - X[lo] * m.p_B_com[b]) / span;
      const Eigen::AngleAxisd turn(X[hi].linear() * X[lo].linear().transpose());
      frames[i].bodies[b].w_W = turn.axis() * (turn.angle() / span);
    }
  }
  return out;
}

JointReport analyze_joint(const JointMeta& m, const std::vector<Run>& raw_runs, const AnalysisOptions& o) {
  if (m.proximal < 0 || m.distal < 0) throw InputError("recording: proximal and distal bones are not named");
  std::vector<Run> runs;
  for (const Run& run : raw_runs) runs.push_back(smoothed(m, run, o.smoothing_s));
  JointReport r;
  for (const Run& run : runs) r.angles[run.name] = run_angles(m, run);
  for (const Run& run : runs)
    for (const State& s : run.recording.frames)
      for (const ContactPoint& c : s.body_contacts)
        if (c.penetration_m > r.max_penetration_m) {
          r.max_penetration_m = c.penetration_m;
          std::ostringstream w;
          w << m.bodies[static_cast<std::size_t>(c.body_a)] << "-" << m.bodies[static_cast<std::size_t>(c.body_b)] << " at " << s.time_s << " s (" << run.name << ")";
          r.max_penetration_where = w.str();
        }

  // The unloaded sweep: "flexion" (passive), "unloaded" (laxity) or the active run.
  const Run* ref = nullptr;
  for (const char* name : {"flexion", "unloaded", "active"})
    if ((ref = find_run(runs, name))) break;
  if (!ref) {
    if (find_run(runs, "settle")) return r;  // nothing moves: angles and penetration only
    throw InputError("recording: no flexion, unloaded or active run to analyse");
  }
  r.reference_run = ref->name;
  const RunAngles& a = r.angles[ref->name];
  const std::vector<std::size_t>& branch = a.flexing;
  if (branch.size() < 3) throw ProcessError("run '" + ref->name + "': the joint did not flex (fewer than 3 frames on the flexing branch)");

  // ROM: the extremes after settling, and what held the joint there.
  {
    std::size_t start = branch.front();
    std::size_t top = branch.back(), bottom = top;
    for (std::size_t i = top; i < a.flexion.size(); ++i)
      if (a.flexion[i] < a.flexion[bottom]) bottom = i;
    if (bottom == top) {
      bottom = start;
      for (std::size_t i = start; i <= top; ++i)
        if (a.flexion[i] < a.flexion[bottom]) bottom = i;
    }
    r.rom.flexion_rad = a.flexion[top];
    r.rom.extension_rad = a.flexion[bottom];
    r.carrying_angle_rad = a.valgus[bottom];
    const bool servo = ref->name != "active";
    if (!servo) {
      r.rom.flexion.limited_by = r.rom.extension.limited_by = "active motion (no servo)";
    } else {
      r.rom.flexion.limited_by = a.flexion[top] >= m.max_flexion_target_rad - kDeg ? "not reached (servo target)" : limiter(m, *ref, top, r.rom.flexion);
      r.rom.extension.limited_by =
          a.flexion[bottom] <= m.min_flexion_target_rad + kDeg ? "not reached (servo target)" : limiter(m, *ref, bottom, r.rom.extension);
    }
  }

  // Valgus-varus range and COR paths over the flexing branch.
  std::vector<double> flexion;
  std::vector<Eigen::Isometry3d> X_AD;
  std::vector<Eigen::Vector3d> p, c, v, w;
  std::vector<double> valgus, internal;
  const auto d = static_cast<std::size_t>(m.distal);
  for (const std::size_t i : branch) {
    const State& s = ref->recording.frames[i];
    const Eigen::Isometry3d X_WA = X_WA_of(m, s);
    const Eigen::Isometry3d X = X_WA.inverse() * s.bodies[d].X_WB;
    flexion.push_back(a.flexion[i]);
    X_AD.push_back(X);
    // Four-point: the marker far from the axis. Velocity method: a point near the axis, whose
    // velocity is small, so that errors in it move the screw axis least.
    const Eigen::Vector3d c_W = s.bodies[d].X_WB * m.p_D_centre;
    const Eigen::Vector3d com_W = s.bodies[d].X_WB * m.p_B_com[d];
    const Eigen::Vector3d v_W = s.bodies[d].v_W_com + s.bodies[d].w_W.cross(c_W - com_W);
    p.push_back(X_WA.inverse() * (s.bodies[d].X_WB * m.p_D_track));
    c.push_back(X_WA.inverse() * c_W);
    v.push_back(X_WA.linear().transpose() * v_W);
    w.push_back(X_WA.linear().transpose() * s.bodies[d].w_W);
    valgus.push_back(a.valgus[i]);
    internal.push_back(a.internal[i]);
  }
  const auto [vmin, vmax] = std::minmax_element(valgus.begin(), valgus.end());  // the branch has at least 3 frames
  r.valgus_range_rad = *vmax - *vmin;
  const auto [imin, imax] = std::minmax_element(internal.begin(), internal.end());
  r.internal_range_rad = *imax - *imin;
  r.valgus_reversals = analysis::reversals(valgus, 0.5 * kDeg);
  r.cor = {analysis::cor_four_point(flexion, p, o.cor), analysis::cor_velocity(flexion, c, v, w, o.cor),
           analysis::cor_window_fit(flexion, X_AD, o.cor), analysis::cor_helical_axis(flexion, X_AD, o.cor)};
  for (const auto& path : r.cor) r.cor_range.push_back(analysis::path_range(path));
  r.flexion_axis = analysis::axis_motion(r.cor[3]);

  // Moment arms of the muscles over the flexing branch, where the excursion fit's window lies
  // inside the swept range (at its ends the angle stalls while the length still settles).
  const auto [lo_it, hi_it] = std::minmax_element(flexion.begin(), flexion.end());
  const std::vector<double> g = grid(*lo_it + o.moment_arm_half_window_rad, *hi_it - o.moment_arm_half_window_rad, o.grid_step_rad);
  for (std::size_t t = 0; t < m.tissues.size(); ++t) {
    if (m.tissues[t].kind != TissueKind::muscle) continue;
    MomentArmCurve c;
    c.muscle = m.tissues[t].name;
    c.flexion = g;
    std::vector<double> length, perpendicular;
    for (const std::size_t i : branch) {
      const State& s = ref->recording.frames[i];
      const TissueState& ts = s.tissues[t];
      length.push_back(ts.length_m);
      const Eigen::Isometry3d X_WA = X_WA_of(m, s);
      const Eigen::Vector3d p_axis = X_WA.translation(), axis = X_WA.linear().col(2);
      auto world = [&](const Attachment& a) { return a.body < 0 ? a.p_B : Eigen::Vector3d(s.bodies[static_cast<std::size_t>(a.body)].X_WB * a.p_B); };
      const Eigen::Vector3d p_ins = world(m.tissues[t].insertion);
      // The line of action where the path crosses the joint (recordings with the path's points);
      // else, or when no segment crosses (a muscle inserting at the joint), at the insertion.
      std::vector<Eigen::Vector3d> path{world(m.tissues[t].origin)};
      path.insert(path.end(), ts.p_W_nodes.begin(), ts.p_W_nodes.end());
      path.push_back(p_ins);
      const Eigen::Vector3d forearm = -(s.bodies[static_cast<std::size_t>(m.distal)].X_WB * m.X_DF).linear().col(1);
      const int k = ts.p_W_nodes.empty() ? -1 : analysis::crossing_segment(path, p_axis, axis, X_WA.linear().col(1), forearm);
      double arm = kNaN;
      if (k >= 0 && (path[static_cast<std::size_t>(k)] - path[static_cast<std::size_t>(k) + 1]).norm() > 0) {
        const Eigen::Vector3d u = (path[static_cast<std::size_t>(k)] - path[static_cast<std::size_t>(k) + 1]).normalized();
        arm = analysis::moment_arm_perpendicular(path[static_cast<std::size_t>(k) + 1], u, p_axis, axis);
      } else if (ts.u_W_insertion.squaredNorm() > 0.5) {
        arm = analysis::moment_arm_perpendicular(p_ins, ts.u_W_insertion, p_axis, axis);
      }
      perpendicular.push_back(arm);
    }
    c.excursion_m = analysis::moment_arm_excursion(flexion, length, g, o.moment_arm_half_window_rad);
    c.perpendicular_m = analysis::resample(flexion, perpendicular, g);
    c.excursion_peak = analysis::peak(g, c.excursion_m);
    c.perpendicular_peak = analysis::peak(g, c.perpendicular_m);
    r.moment_arms.push_back(std::move(c));
  }

  // Laxity: loaded minus unloaded valgus at matched flexion, per load magnitude.
  std::vector<double> loads;
  for (const Run& run : runs)
    if (run.load_N > 0) loads.push_back(run.load_N);
  std::sort(loads.begin(), loads.end());
  auto branch_curve = [&](const RunAngles& ra, std::vector<double>& x, std::vector<double>& y) {
    for (const std::size_t i : ra.flexing) x.push_back(ra.flexion[i]), y.push_back(ra.valgus[i]);
  };
  std::vector<double> x0, y0;
  branch_curve(a, x0, y0);
  for (const double load : loads) {
    const Run* valgus = nullptr;
    const Run* varus = nullptr;
    for (const Run& run : runs) {
      if (run.load_N == load) valgus = &run;
      if (run.load_N == -load) varus = &run;
    }
    if (!valgus || !varus) continue;
    LaxityCurve c;
    c.load_N = load;
    std::vector<double> xv, yv, xr, yr;
    branch_curve(r.angles[valgus->name], xv, yv);
    branch_curve(r.angles[varus->name], xr, yr);
    const double lo = std::max({x0.front(), xv.front(), xr.front()});
    const double hi = std::min({x0.back(), xv.back(), xr.back()});
    c.flexion = grid(lo, hi, o.grid_step_rad);
    const std::vector<double> base = analysis::resample(x0, y0, c.flexion), vg = analysis::resample(xv, yv, c.flexion),
                              vr = analysis::resample(xr, yr, c.flexion);
    for (std::size_t k = 0; k < c.flexion.size(); ++k) {
      c.valgus_rad.push_back(vg[k] - base[k]);
      c.varus_rad.push_back(vr[k] - base[k]);
    }
    // Loaded minus unloaded valgus at f: NaN outside the sweeps.
    auto at = [&](double f) {
      const std::vector<double> x = {f};
      LaxityCurve::At out;
      out.flexion_rad = f;
      out.valgus_rad = analysis::resample(xv, yv, x)[0] - analysis::resample(x0, y0, x)[0];
      out.varus_rad = analysis::resample(xr, yr, x)[0] - analysis::resample(x0, y0, x)[0];
      out.mean_rad = 0.5 * (out.valgus_rad - out.varus_rad);
      return out;
    };
    const LaxityCurve::At main = at(o.laxity_at_rad);
    c.valgus_at_rad = main.valgus_rad;
    c.varus_at_rad = main.varus_rad;
    c.at_rad = main.mean_rad;
    for (const double f : o.laxity_report_rad)
      if (const LaxityCurve::At x = at(f); std::isfinite(x.mean_rad)) c.at_angles.push_back(x);
    r.laxity.push_back(std::move(c));
  }
  return r;
}

}  // namespace arthro::sim
