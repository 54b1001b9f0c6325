// Whether the equilibrium model has more than one rest pose where the dynamic model disagrees
// with it (docs/simulation.md, "One contact law in both models").
//
// For each STEP degrees of flexion on the rising half of a dynamic passive sweep, the dynamic
// frame nearest that flexion is taken as a start and the equilibrium model is solved from it,
// under the servo target of that frame. It is solved from the equilibrium sweep's own pose
// nearest that target as well. If the two solutions are far apart and both are minima (positive
// smallest Hessian eigenvalue), the equilibrium is not unique there: the dynamic model rests in
// another minimum. Prints, per flexion: how far the dynamic pose moved to rest, how far apart the
// two minima are (ulna centre and orientation, radius origin and orientation), their energies
// and smallest eigenvalues.
//
// With `holds` for STEP_DEG, the frames compared are instead the last of each of the dynamic
// sweep's holds of at least a second (a servo target held still: the dynamic model at rest
// there), and the equilibrium sweep's pose nearest that target.
//
// usage: equilibrium_minima JOINT.yaml DYNAMIC_DIR EQUILIBRIUM_DIR [STEP_DEG|holds] [KEY=VALUE ...]
//   (KEY=VALUE: joint spec overrides, as `arthro simulate --set`; both recordings from that spec)
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "common/error.h"
#include "pipeline/joint_config.h"
#include "pipeline/recording_io.h"
#include "sim/equilibrium.h"

namespace {

using namespace arthro;
constexpr double kDeg = M_PI / 180.0;

const sim::Run& flexion_run(const pipeline::LoadedRecording& r, const std::string& dir) {
  for (const sim::Run& run : r.runs)
    if (run.name == "flexion") return run;
  throw InputError(dir + ": no flexion run (record the flexion-passive protocol)");
}

// The frames of the rising half after settling, each a new highest flexion.
std::vector<std::size_t> rising(const sim::Joint& joint, const sim::Run& run) {
  std::vector<std::size_t> out;
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < run.recording.frames.size(); ++i) {
    const sim::State& s = run.recording.frames[i];
    if (s.time_s < run.settle_end_s - 1e-9) continue;
    const double f = sim::flexion_of(joint, s.bodies).angle;
    if (f < top - 10 * kDeg) break;
    if (f > top) top = f, out.push_back(i);
  }
  return out;
}

// The last frame of every hold of the servo target that lasts at least a second.
std::vector<std::size_t> hold_ends(const sim::Run& run) {
  std::vector<std::size_t> out;
  const auto& frames = run.recording.frames;
  std::size_t start = 0;
  for (std::size_t i = 1; i <= frames.size(); ++i) {
    if (i < frames.size() && run.servo_target_rad[i] == run.servo_target_rad[start]) continue;
    if (std::isfinite(run.servo_target_rad[start]) && frames[i - 1].time_s - frames[start].time_s >= 1.0) out.push_back(i - 1);
    start = i;
  }
  return out;
}

std::vector<std::size_t> all_frames(const sim::Run& run) {
  std::vector<std::size_t> out(run.recording.frames.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = i;
  return out;
}

double rotation_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return Eigen::AngleAxisd(a.transpose() * b).angle() / kDeg; }

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s JOINT.yaml DYNAMIC_DIR EQUILIBRIUM_DIR [STEP_DEG] [KEY=VALUE ...]\n", argv[0]);
    return 2;
  }
  try {
    double step = 10.0;
    bool holds = false;
    std::vector<std::string> sets;
    for (int a = 4; a < argc; ++a) {
      const std::string arg = argv[a];
      if (arg.find('=') != std::string::npos) sets.push_back(arg);
      else if (arg == "holds") holds = true;
      else step = std::stod(arg);
    }
    sim::JointSpec spec = pipeline::load_joint_spec(argv[1], sets);
    spec.model = sim::JointModel::equilibrium;
    Progress quiet;
    const sim::Joint joint = sim::build_joint(spec, quiet);
    sim::JointEnergy energy(joint);
    energy.initial();
    const pipeline::LoadedRecording dyn = pipeline::read_recording(argv[2]), eq = pipeline::read_recording(argv[3]);
    const sim::Run& drun = flexion_run(dyn, argv[2]);
    const sim::Run& erun = flexion_run(eq, argv[3]);
    const std::vector<std::size_t> dframes = rising(joint, drun), eframes = rising(joint, erun);
    if (dframes.empty() || eframes.empty()) throw InputError("no rising half of the sweep in the recordings");
    const std::vector<std::size_t> held = holds ? hold_ends(drun) : std::vector<std::size_t>{};
    if (holds && held.empty()) throw InputError(std::string(argv[2]) + ": no hold of a second or more in the dynamic sweep");
    const std::vector<bool> all(static_cast<std::size_t>(energy.size()), true);
    const int d = joint.distal, r = joint.radius;

    std::printf("flexion_deg  dyn_to_rest_mm  dyn_to_rest_deg  radius_to_rest_mm  radius_to_rest_deg  ulna_apart_mm  ulna_apart_deg  radius_apart_mm  radius_apart_deg  E_from_dyn_J  E_from_eq_J  eig_from_dyn  eig_from_eq\n");
    // The frames compared: the dynamic frame nearest each STEP of flexion, or each hold's last.
    std::vector<std::size_t> compared = held;
    if (!holds) {
      const double top = sim::flexion_of(joint, drun.recording.frames[dframes.back()].bodies).angle / kDeg;
      for (double f = step; f <= top; f += step) {
        std::size_t best = dframes.front();
        for (const std::size_t i : dframes)
          if (std::abs(sim::flexion_of(joint, drun.recording.frames[i].bodies).angle - f * kDeg) <
              std::abs(sim::flexion_of(joint, drun.recording.frames[best].bodies).angle - f * kDeg))
            best = i;
        compared.push_back(best);
      }
    }
    for (const std::size_t best : compared) {
      const double f = sim::flexion_of(joint, drun.recording.frames[best].bodies).angle / kDeg;
      // The equilibrium frame nearest the dynamic frame's servo target.
      const double target = drun.servo_target_rad[best];
      std::size_t near = eframes.front();
      for (const std::size_t i : (holds ? all_frames(erun) : eframes))
        if (std::abs(erun.servo_target_rad[i] - target) < std::abs(erun.servo_target_rad[near] - target)) near = i;

      sim::EnergyInputs in;
      in.servo_target_rad = target;
      in.servo_stiffness_Nm_per_rad = spec.passive.servo.stiffness_Nm_per_rad;
      in.servo_max_torque_Nm = spec.passive.servo.max_torque_Nm;
      in.pronation_stiffness_Nm_per_rad = spec.passive.pronation.stiffness_Nm_per_rad;
      auto start_of = [&](const sim::State& s) {
        std::vector<Eigen::Isometry3d> X;
        for (const sim::BodyState& b : s.bodies) X.push_back(b.X_WB);
        return energy.parameters(X, energy.wrapping_nodes(s));
      };
      // As a sweep's first pose: the chains settle on the bones, the bones on the chains, then both.
      auto rest = [&](const sim::State& s, const char* from, sim::RunSolve& report) {
        char where[96];
        std::snprintf(where, sizeof where, "from the %s pose at %.0f deg", from, f);
        Eigen::VectorXd q = start_of(s);
        if (!energy.node_blocks().empty()) {
          std::vector<bool> nodes(all.size(), false), bones(all.size(), false);
          for (const auto& [first, count] : energy.node_blocks())
            for (int k = 0; k < count; ++k) nodes[static_cast<std::size_t>(first + k)] = true;
          for (int i = 0; i < energy.pose_size(); ++i) bones[static_cast<std::size_t>(i)] = true;
          q = sim::solve_equilibrium(energy, q, nodes, sim::EnergyInputs{}, spec.equilibrium, std::string(where) + " (chains)").q;
          if (holds && from[0] == 'd') {
            // The equilibrium model's residual on the bones at the dynamic model's rest.
            const Eigen::VectorXd g = energy.evaluate(q, in, true).gradient.head(energy.pose_size());
            std::printf("  at the dynamic rest (%.1f deg): dE/dq of the bones =", f);
            for (Eigen::Index k = 0; k < g.size(); ++k) std::printf(" %.2e", g[k]);
            std::printf("  (per rad, per mm)\n");
            sim::EnergyInputs bare = in;
            bare.pronation_stiffness_Nm_per_rad = 0.0;
            const Eigen::VectorXd gp = g - energy.evaluate(q, bare, true).gradient.head(energy.pose_size());
            std::printf("    of which the pronation hold's (pronation %.3f deg):", sim::pronation_of(joint, s.bodies).angle / kDeg);
            for (Eigen::Index k = 0; k < gp.size(); ++k) std::printf(" %.2e", gp[k]);
            std::printf("\n");
            // Term by term: each tissue's pull on the bones, and each pair's contact resultant,
            // in the dynamic recording and in the equilibrium model at the same bone pose.
            const sim::State es = energy.state(q, in, s.time_s);
            const auto& names = joint.model.tissues;
            for (std::size_t t = 0; t < s.tissues.size() && t < es.tissues.size(); ++t) {
              const Eigen::Vector3d dfo = s.tissues[t].f_W_origin - es.tissues[t].f_W_origin, dfi = s.tissues[t].f_W_insertion - es.tissues[t].f_W_insertion;
              // How far apart the two models' chain nodes are (the farthest node).
              double nodes_apart = 0;
              const auto& nd = s.tissues[t].p_W_nodes;
              const auto& ne = es.tissues[t].p_W_nodes;
              for (std::size_t k = 0; k < nd.size() && k < ne.size(); ++k) nodes_apart = std::max(nodes_apart, (nd[k] - ne[k]).norm());
              if (std::max(dfo.norm(), dfi.norm()) > 0.02) {
                std::printf("    %-32s tension dyn %.3f eq %.3f N; origin force apart %.3f N, insertion %.3f N", names[t].name.c_str(), s.tissues[t].tension_N,
                            es.tissues[t].tension_N, dfo.norm(), dfi.norm());
                if (!nd.empty() && nd.size() == ne.size()) std::printf("; nodes up to %.2f mm apart", nodes_apart / 1e-3);
                std::printf("\n");
              }
            }
            auto resultant = [](const sim::State& st, int a, int b) {
              Eigen::Vector3d f = Eigen::Vector3d::Zero();
              for (const sim::ContactPoint& c : st.body_contacts)
                if (c.body_a == a && c.body_b == b) f += c.force_N * c.n_W;
                else if (c.body_a == b && c.body_b == a) f -= c.force_N * c.n_W;
              return f;
            };
            for (std::size_t a = 0; a < s.bodies.size(); ++a)
              for (std::size_t b = a + 1; b < s.bodies.size(); ++b) {
                const Eigen::Vector3d fd = resultant(s, static_cast<int>(a), static_cast<int>(b)), fe = resultant(es, static_cast<int>(a), static_cast<int>(b));
                if (fd.norm() + fe.norm() > 0)
                  std::printf("    contact %s-%s: dyn [%.2f %.2f %.2f] eq [%.2f %.2f %.2f] N\n", joint.model.bodies[a].name.c_str(), joint.model.bodies[b].name.c_str(), fd.x(),
                              fd.y(), fd.z(), fe.x(), fe.y(), fe.z());
              }
          }
          q = sim::solve_equilibrium(energy, q, bones, in, spec.equilibrium, std::string(where) + " (bones)").q;
        }
        const sim::SolveResult out = sim::solve_equilibrium(energy, q, all, in, spec.equilibrium, where);
        report = out.report;
        return out.q;
      };
      const sim::State& ds = drun.recording.frames[best];
      sim::RunSolve rd, re;
      Eigen::VectorXd qd, qe;
      try {
        qd = rest(ds, "dynamic", rd);
        qe = rest(erun.recording.frames[near], "equilibrium", re);
      } catch (const ProcessError& e) {
        std::printf("%11.1f  %s\n", f, e.what());
        continue;
      }
      const std::vector<Eigen::Isometry3d> Xd = energy.poses(qd), Xe = energy.poses(qe);
      const Eigen::Vector3d cd = Xd[static_cast<std::size_t>(d)] * joint.p_D_centre, ce = Xe[static_cast<std::size_t>(d)] * joint.p_D_centre;
      const Eigen::Vector3d c0 = ds.bodies[static_cast<std::size_t>(d)].X_WB * joint.p_D_centre;
      const double moved_mm = (cd - c0).norm() * 1e3;
      const double moved_deg = rotation_deg(ds.bodies[static_cast<std::size_t>(d)].X_WB.linear(), Xd[static_cast<std::size_t>(d)].linear());
      double radius_mm = 0, radius_deg = 0, radius_moved_mm = 0, radius_moved_deg = 0;
      if (r >= 0) {
        radius_moved_mm = (Xd[static_cast<std::size_t>(r)].translation() - ds.bodies[static_cast<std::size_t>(r)].X_WB.translation()).norm() * 1e3;
        radius_moved_deg = rotation_deg(ds.bodies[static_cast<std::size_t>(r)].X_WB.linear(), Xd[static_cast<std::size_t>(r)].linear());
        radius_mm = (Xd[static_cast<std::size_t>(r)].translation() - Xe[static_cast<std::size_t>(r)].translation()).norm() * 1e3;
        radius_deg = rotation_deg(Xd[static_cast<std::size_t>(r)].linear(), Xe[static_cast<std::size_t>(r)].linear());
      }
      std::printf("%11.1f  %14.3f  %15.3f  %17.3f  %18.3f  %13.3f  %14.3f  %15.3f  %16.3f  %12.6g  %11.6g  %12.3g  %11.3g\n", f, moved_mm, moved_deg, radius_moved_mm,
                  radius_moved_deg, (cd - ce).norm() * 1e3,
                  rotation_deg(Xd[static_cast<std::size_t>(d)].linear(), Xe[static_cast<std::size_t>(d)].linear()), radius_mm, radius_deg,
                  energy.evaluate(qd, in, false).energy_J, energy.evaluate(qe, in, false).energy_J, rd.min_eigenvalue, re.min_eigenvalue);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "equilibrium_minima: %s\n", e.what());
    return dynamic_cast<const InputError*>(&e) ? 2 : 1;
  }
  return 0;
}
