// Where the implanted joint's COR noise comes from: the joint implanted with TRUTH and with
// TRUTH moved by DELTA in one parameter, compared stage by stage — the implanted bone, its
// contact mesh, the simulated motion over time — and the COR RMS between the two as the
// optimiser's objective measures it. Optional changes of the model (the implanted bone's full
// mesh as contact mesh, a notch congruent with the truth, spring-damper contact, solver
// iterations) are applied to both joints.
// Exit 2 for bad arguments or input, 1 when a stage fails.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "common/error.h"
#include "common/units.h"
#include "mesh/implant/family.h"
#include "mesh/mesh_io.h"
#include "mesh/normals.h"
#include "optimize/implant_objective.h"
#include "pipeline/implant_config.h"
#include "pipeline/internal/study.h"
#include "pipeline/joint_config.h"
#include "sim/joint.h"
#include "sim/protocol.h"

using namespace arthro;

namespace {

// Counts, and the geometry as point sets: each vertex of a to its nearest in b (indices may
// differ for the same surface).
void compare_meshes(const char* what, const TriMesh& a, const TriMesh& b) {
  std::printf("%s: %ld/%ld vertices, %ld/%ld faces", what, static_cast<long>(a.num_vertices()), static_cast<long>(b.num_vertices()),
              static_cast<long>(a.num_faces()), static_cast<long>(b.num_faces()));
  const bool same_order = a.num_vertices() == b.num_vertices() && a.num_faces() == b.num_faces() && (a.F.array() == b.F.array()).all();
  std::printf(", faces %s", same_order ? "in the same order" : "numbered differently");
  double worst = 0;
  int far = 0;
  for (Eigen::Index i = 0; i < a.num_vertices(); ++i) {
    const double nearest = std::sqrt((b.V.rowwise() - a.V.row(i)).rowwise().squaredNorm().minCoeff());
    worst = std::max(worst, nearest);
    if (nearest > 1e-6) ++far;
  }
  std::printf("; vertex sets: farthest from its nearest %.3g um, %d vertices farther than 1 um\n", worst * 1e6, far);
}

// The distal bone's articular shell replaced by spheres on `surface_P` (the proximal bone's
// articular surface, its body frame) offset along its normals so they touch its cartilage with
// `gap_m` to spare at the initial pose: a notch congruent with that surface. Only the part of
// the surface within `reach_m` of the old articular spheres is used; the shaft spheres stay.
void make_congruent(sim::Joint& joint, const sim::JointSpec& spec, const TriMesh& surface_P, double reach_m, double gap_m) {
  const sim::Body& prox = joint.model.bodies[static_cast<std::size_t>(joint.proximal)];
  sim::Body& dist = joint.model.bodies[static_cast<std::size_t>(joint.distal)];
  const sim::BoneSpec& ds = spec.anatomy.bones[static_cast<std::size_t>(joint.distal)];
  const double cartilage_P = spec.anatomy.bones[static_cast<std::size_t>(joint.proximal)].cartilage_m;
  const Eigen::Isometry3d X_DP = dist.X_WB.inverse() * prox.X_WB;
  std::vector<Eigen::Vector3d> old_articular, kept;
  for (Eigen::Index k = 0; k < dist.shape.centres_B.rows(); ++k) {
    const Eigen::Vector3d c = dist.shape.centres_B.row(k).transpose();
    (ds.articular.contains(c) ? old_articular : kept).push_back(c);
  }
  const Eigen::MatrixX3d normals = mesh::vertex_normals(surface_P);
  std::vector<Eigen::Vector3d> centres;
  for (Eigen::Index v = 0; v < surface_P.num_vertices(); ++v) {
    const Eigen::Vector3d p_D = X_DP * Eigen::Vector3d(surface_P.V.row(v).transpose());
    if (std::none_of(old_articular.begin(), old_articular.end(), [&](const Eigen::Vector3d& c) { return (c - p_D).norm() < reach_m; })) continue;
    const Eigen::Vector3d n_D = X_DP.linear() * Eigen::Vector3d(normals.row(v).transpose());
    centres.push_back(p_D + n_D * (cartilage_P + dist.shape.radius_m + gap_m));
  }
  TriMesh region;
  region.V.resize(static_cast<Eigen::Index>(centres.size()), 3);
  for (std::size_t k = 0; k < centres.size(); ++k) region.V.row(static_cast<Eigen::Index>(k)) = centres[k].transpose();
  region.F.resize(0, 3);
  const Eigen::MatrixX3d notch = sim::sphere_shell(region, dist.shape.radius_m, ds.shell_spacing_m).centres_B;
  dist.shape.centres_B.resize(notch.rows() + static_cast<Eigen::Index>(kept.size()), 3);
  dist.shape.centres_B.topRows(notch.rows()) = notch;
  for (std::size_t k = 0; k < kept.size(); ++k) dist.shape.centres_B.row(notch.rows() + static_cast<Eigen::Index>(k)) = kept[k].transpose();
  std::printf("congruent notch: %ld spheres from %zu surface points (was %zu articular spheres)\n", static_cast<long>(notch.rows()), centres.size(),
              old_articular.size());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"two implants a tiny parameter change apart, compared stage by stage: where the COR noise comes from"};
  std::string joint_file, truth_file, parameter, protocol_name = "flexion-passive";
  double delta = 0, stiffness = 0, damping = 0;
  int iterations = 0, rows = 0;
  bool full = false;
  app.add_option("JOINT", joint_file, "joint spec YAML")->required();
  app.add_option("TRUTH", truth_file, "implant parameter file (`arthro implant defaults` shape)")->required();
  app.add_option("PARAMETER", parameter, "the parameter changed")->required();
  app.add_option("DELTA", delta, "its change, in the parameter's unit")->required();
  app.add_option("--protocol", protocol_name, "flexion-passive or laxity")->capture_default_str();
  std::string model;
  app.add_option("--model", model, "equilibrium or dynamic (default: the spec's model key)")->check(CLI::IsMember({"equilibrium", "dynamic"}));
  bool congruent = false, cor_points = false;
  app.add_flag("--congruent-notch", congruent, "the distal bone's articular spheres replaced by a notch shaped to TRUTH's implanted surface (both joints)");
  app.add_flag("--full-contact-mesh", full, "the implanted bone's whole mesh as its contact mesh (no decimation)");
  app.add_option("--contact-stiffness-N-per-m", stiffness, "spring-damper contact between bones (split impulse off); 0: rigid")->check(CLI::NonNegativeNumber);
  app.add_option("--contact-damping-Ns-per-m", damping, "with --contact-stiffness-N-per-m")->check(CLI::NonNegativeNumber);
  app.add_option("--iterations", iterations, "solver iterations (0: the spec's)")->check(CLI::NonNegativeNumber);
  double trim_deg = -1, overlap_deg = -1, window_deg = -1;
  app.add_option("--cor-trim-deg", trim_deg, "flexion left out at each end of the shared range (default: the objective's)")->check(CLI::Range(0.0, 90.0));
  app.add_option("--min-overlap-deg", overlap_deg, "least shared flexion after trimming (default: the objective's)")->check(CLI::Range(0.0, 180.0));
  app.add_option("--cor-window-deg", window_deg, "rotation each helical axis spans (default: the objective's)")->check(CLI::Range(1.0, 90.0));
  std::string meshes_dir;
  app.add_option("--write-meshes", meshes_dir, "write both implanted bones (implanted_a.stl, implanted_b.stl, bone frame) to this folder before building the joints");
  app.add_option("--timeline", rows, "print this many rows of the two motions over time (0: none)")->check(CLI::NonNegativeNumber);
  app.add_flag("--cor-points", cor_points, "print both COR paths (the objective's helical axes, every degree both have) and how far apart they are");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    const sim::Protocol protocol = sim::parse_protocol(protocol_name);
    if (protocol != sim::Protocol::flexion_passive && protocol != sim::Protocol::laxity)
      throw InputError("--protocol: '" + protocol_name + "' has no passive sweep (expected flexion-passive or laxity)");
    sim::JointSpec spec = pipeline::load_joint_spec(joint_file);
    if (!model.empty()) spec.model = sim::parse_joint_model(model, "--model");
    if (spec.model == sim::JointModel::equilibrium && (congruent || stiffness > 0 || iterations > 0))
      throw InputError("--congruent-notch, --contact-stiffness-N-per-m and --iterations change the dynamic model's contact: not with the equilibrium model");
    const pipeline::ImplantParameters truth = pipeline::read_implant_parameters(truth_file);
    const auto& family = mesh::implant::family(truth.family);
    const int k = mesh::implant::parameter_index(family, parameter);
    if (k < 0) throw InputError("PARAMETER: '" + parameter + "' is not a parameter of " + family.name());
    if (!std::isfinite(delta)) throw InputError("DELTA: must be finite");
    if (damping > 0 && !(stiffness > 0)) throw InputError("--contact-damping-Ns-per-m: needs --contact-stiffness-N-per-m (rigid contact has no damper)");

    Progress quiet;
    optimize::ObjectiveSettings settings;
    settings.family = truth.family;
    if (trim_deg >= 0) settings.cor_trim_rad = trim_deg * kDegToRad;
    if (overlap_deg >= 0) settings.min_overlap_rad = overlap_deg * kDegToRad;
    if (window_deg > 0) settings.cor_window_rad = window_deg * kDegToRad;
    const optimize::JointMeasure native = optimize::measure_joint(spec, 0.0, quiet, settings.cor_window_rad);
    const optimize::ImplantObjective objective(spec, pipeline::internal::placement_for(spec, family), settings, optimize::Targets{native}, truth.values);
    std::vector<double> moved = truth.values;
    moved[static_cast<std::size_t>(k)] += delta;
    double seat_a = 0, seat_b = 0;
    sim::JointSpec sa = objective.implanted_spec(truth.values, nullptr, &seat_a);
    sim::JointSpec sb = objective.implanted_spec(moved, nullptr, &seat_b);
    const auto bone = static_cast<std::size_t>(objective.bone_index());  // the implanted bone
    if (full) sa.anatomy.bones[bone].contact_faces = sb.anatomy.bones[bone].contact_faces = 0;
    std::printf("seat %.9f / %.9f mm\n", seat_a * 1e3, seat_b * 1e3);
    if (!meshes_dir.empty()) {
      std::filesystem::create_directories(meshes_dir);
      mesh::write_mesh(std::filesystem::path(meshes_dir) / "implanted_a.stl", *sa.anatomy.bones[bone].mesh);
      mesh::write_mesh(std::filesystem::path(meshes_dir) / "implanted_b.stl", *sb.anatomy.bones[bone].mesh);
    }

    sim::Joint ja = sim::build_joint(sa, quiet);
    sim::Joint jb = sim::build_joint(sb, quiet);
    for (sim::Joint* j : {&ja, &jb}) {
      if (iterations > 0) j->model.solver.iterations = iterations;
      if (stiffness > 0) {
        // Bullet combines two bodies' stiffness in series and adds their damping: each bone
        // gets twice the stiffness and half the damping so a bone pair has the values asked.
        j->model.solver.split_impulse = false;
        for (auto& b : j->model.bodies) {
          b.material.contact_stiffness_N_per_m = 2 * stiffness;
          b.material.contact_damping_Ns_per_m = damping / 2;
        }
      }
    }
    if (congruent) {
      make_congruent(ja, sa, *sa.anatomy.bones[bone].mesh, 4e-3, 0.1e-3);
      make_congruent(jb, sa, *sa.anatomy.bones[bone].mesh, 4e-3, 0.1e-3);
    }
    compare_meshes("implanted bone", *sa.anatomy.bones[bone].mesh, *sb.anatomy.bones[bone].mesh);
    compare_meshes("contact mesh", ja.model.bodies[bone].shape.mesh, jb.model.bodies[bone].shape.mesh);

    const std::vector<sim::Run> ra = sim::run_protocol(ja, protocol, quiet);
    const std::vector<sim::Run> rb = sim::run_protocol(jb, protocol, quiet);
    // A motion too short for the COR comparison still gets its timeline; the exit code says so.
    int status = 0;
    try {
      const optimize::JointMeasure ma = optimize::measure_runs(ja, protocol, ra, settings.cor_window_rad);
      const optimize::JointMeasure mb = optimize::measure_runs(jb, protocol, rb, settings.cor_window_rad);
      const std::vector<double>&fa = ma.cor_flexion_rad, &fb = mb.cor_flexion_rad;
      const double rms = optimize::cor_path_rms(fa, ma.cor_A, fb, mb.cor_A, settings.cor_step_rad, settings.min_overlap_rad, settings.cor_trim_rad);
      if (cor_points) {
        std::printf("  flexion [deg]  COR a [mm] (x y z, humerus frame)  COR b [mm]  apart [mm]\n");
        for (std::size_t i = 0, k = 0; i < fa.size(); ++i) {
          while (k < fb.size() && fb[k] < fa[i] - 1e-9) ++k;
          if (k == fb.size()) break;
          if (std::abs(fb[k] - fa[i]) > 1e-9) continue;
          const Eigen::Vector3d pa = ma.cor_A[i] * 1e3, pb = mb.cor_A[k] * 1e3;
          std::printf("  %7.1f  %8.4f %8.4f %8.4f  %8.4f %8.4f %8.4f  %7.4f\n", fa[i] / kDegToRad, pa.x(), pa.y(), pa.z(), pb.x(), pb.y(), pb.z(), (pa - pb).norm());
        }
      }
      const double lo = std::max(fa.front(), fb.front()) + settings.cor_trim_rad;
      const double hi = std::min(fa.back(), fb.back()) - settings.cor_trim_rad;
      std::printf("COR RMS %.7f mm (helical axes over %.0f deg, every %.0f deg, %.0f to %.0f deg of flexion)\n", rms * 1e3, settings.cor_window_rad / kDegToRad,
                  settings.cor_step_rad / kDegToRad, lo / kDegToRad, hi / kDegToRad);
    } catch (const ProcessError& e) {
      std::printf("COR RMS not measured: %s\n", e.what());
      status = 1;
    }

    const auto d = static_cast<std::size_t>(ja.distal);
    for (std::size_t r = 0; rows > 0 && r < ra.size(); ++r) {
      const auto& fa = ra[r].recording.frames;
      const auto& fb = rb[r].recording.frames;
      std::printf("run %s (settling ends at %.2f s)\n  t [s]  flexion a, b [deg]  joint centres apart [um]  orientations apart [deg] (about forearm X, Y, Z)  contacts a, b\n",
                  ra[r].name.c_str(), ra[r].settle_end_s);
      const std::size_t n = std::min(fa.size(), fb.size());
      const std::size_t every = std::max<std::size_t>(1, n / static_cast<std::size_t>(rows));
      for (std::size_t i = 0; i < n; i += every) {
        const Eigen::Isometry3d& xa = fa[i].bodies[d].X_WB;
        const Eigen::Isometry3d& xb = fb[i].bodies[d].X_WB;
        const double apart = (xa * ja.p_D_centre - xb * jb.p_D_centre).norm();
        // The turn from b to a as a rotation vector in b's forearm frame (Y along the forearm).
        const Eigen::AngleAxisd rel((xb.linear() * ja.X_DF.linear()).transpose() * xa.linear() * ja.X_DF.linear());
        const Eigen::Vector3d rv_F = rel.axis() * rel.angle() / kDegToRad;
        std::printf("  %5.2f  %8.2f %8.2f  %10.1f  %8.3f (%7.3f %7.3f %7.3f)  %4d %4d\n", fa[i].time_s, sim::flexion_of(ja, fa[i].bodies).angle / kDegToRad,
                    sim::flexion_of(jb, fb[i].bodies).angle / kDegToRad, apart * 1e6, rv_F.norm(), rv_F.x(), rv_F.y(), rv_F.z(), fa[i].contacts,
                    fb[i].contacts);
      }
    }
    return status;
  } catch (const InputError& e) {
    std::cerr << "cor_noise: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "cor_noise: " << e.what() << "\n";
    return 1;
  }
}
