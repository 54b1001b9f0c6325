// arthro joint adapt on patients made from the sample by a known smooth deformation: scaled
// 0.85-1.2 per axis, bent in two planes, each bone scanned in its own position and orientation,
// and for a left arm mirrored. Where every template point belongs on them is known.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "common/progress.h"
#include "mesh/decimate.h"
#include "mesh/mesh_io.h"
#include "pipeline/joint_config.h"
#include "support/cli_test.h"

namespace arthro::test {
namespace {

constexpr double kMm = 1e-3;
const char* const kBones[] = {"humerus", "ulna", "radius"};

// The patient's world from the sample's: x' = S x + a bend + an S-curve, mirrored first for a
// left arm; then each bone as its scanner saw it, turned and moved.
struct Patient {
  bool left = false;
  Eigen::Isometry3d extra = Eigen::Isometry3d::Identity();  // one more motion of every scan
  Eigen::Vector3d deform(Eigen::Vector3d x) const {
    if (left) x.z() = -x.z();
    const double dy = x.y() + 0.15;
    Eigen::Vector3d y(0.85 * x.x(), 1.2 * x.y(), 1.05 * x.z());
    y.x() += 0.35 * dy * dy;
    y.z() += 0.004 * std::sin(M_PI * dy / 0.3);
    return y;
  }
  Eigen::Isometry3d scanner(const std::string& bone) const {
    const std::map<std::string, Eigen::Isometry3d> m = {
        {"humerus", Eigen::Translation3d(0.12, -0.05, 0.03) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized())},
        {"ulna", Eigen::Translation3d(-0.04, 0.08, 0.01) * Eigen::AngleAxisd(1.9, Eigen::Vector3d(0.3, -1, 0.2).normalized())},
        {"radius", Eigen::Translation3d(0.005, 0.005, 0.3) * Eigen::AngleAxisd(-2.4, Eigen::Vector3d(1, 0, 1).normalized())}};
    return extra * m.at(bone);
  }
  // Where a point of the template's bone (its body frame [m]) is in that bone's scan.
  Eigen::Vector3d truth(const sim::BoneSpec& b, const Eigen::Vector3d& p_B) const { return scanner(b.name) * deform(b.X_WB * p_B); }
};

const sim::JointSpec& sample() {
  static const sim::JointSpec spec = pipeline::load_joint_spec(sample_file("joint.yaml"));
  return spec;
}

const sim::BoneSpec& bone_spec(const std::string& name) {
  for (const sim::BoneSpec& b : sample().anatomy.bones)
    if (b.name == name) return b;
  throw std::runtime_error("no bone " + name);
}

// The sample's bones at 2 000 faces (small meshes for CI).
const TriMesh& template_mesh(const std::string& name) {
  static std::map<std::string, TriMesh> meshes;
  if (!meshes.count(name)) {
    mesh::DecimateConfig c;
    c.cost = mesh::DecimateCost::garland_heckbert;  // the patients these tests were written on
    c.target_faces = 2000;
    Progress quiet;
    meshes[name] = mesh::decimate(mesh::read_mesh(bone_spec(name).mesh_file, LengthUnit::mm), c, quiet).mesh;
  }
  return meshes[name];
}

// The patient's scans written as DIR/BONE.stl; the --bone arguments.
std::string write_patient(const fs::path& dir, const Patient& patient) {
  std::string args;
  for (const char* name : kBones) {
    TriMesh m = template_mesh(name);
    for (Eigen::Index v = 0; v < m.num_vertices(); ++v) m.V.row(v) = patient.truth(bone_spec(name), m.V.row(v).transpose()).transpose();
    if (patient.left) m.F.col(1).swap(m.F.col(2));
    mesh::write_mesh(dir / (std::string(name) + ".stl"), m);
    args += " --bone " + std::string(name) + "=" + (dir / (std::string(name) + ".stl")).string();
  }
  return args;
}

Eigen::Vector3d vec_mm(const nlohmann::json& a) { return Eigen::Vector3d(a[0].get<double>(), a[1].get<double>(), a[2].get<double>()) * kMm; }

Eigen::Isometry3d frame(const nlohmann::json& f) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) X.linear()(i, j) = f["rotation"][i][j].get<double>();
  X.translation() = vec_mm(f["translation_mm"]);
  return X;
}

// The largest distance from the truth of the points adapt carried onto the bones' surfaces
// (within 2 mm of the template's: attachments and landmarks, not centres or via points in the
// soft tissue, which the deformation field only extrapolates), in the patient's scans.
double worst_surface_point(const nlohmann::json& report, const Patient& patient, std::string& which) {
  double worst = 0.0;
  for (const char* name : kBones) {
    const nlohmann::json& b = report["bones"][name];
    const Eigen::Isometry3d input_from_body = frame(b["body_frame_in_input"]);
    for (const nlohmann::json& p : b["points"]) {
      if (std::abs(p["off_surface_mm"].get<double>()) > 2.0) continue;
      const double e = (input_from_body * vec_mm(p["patient_mm"]) - patient.truth(bone_spec(name), vec_mm(p["template_mm"]))).norm();
      if (e > worst) worst = e, which = p["key"].get<std::string>();
    }
  }
  return worst;
}

// `arthro joint adapt` of the sample's spec onto `bones` (--bone arguments), the patient's spec
// written to `spec` and the report beside it as adapt.json; the report read back, or null (and
// the test failed) when the command did not exit 0.
nlohmann::json adapt(const std::string& bones, const fs::path& spec, const std::string& flags = " --faces 2000") {
  const fs::path report = spec.parent_path() / "adapt.json";
  const Result r = arthro("joint adapt " + sample_file("joint.yaml") + bones + flags + " --out " + spec.string() + " --json " + report.string());
  EXPECT_EQ(r.code, 0) << r.out;
  return r.code == 0 ? read_json(report) : nlohmann::json();
}

TEST(JointAdapt, a_deformed_sample_gets_its_points_within_a_millimetre_and_simulates) {
  TempDir dir;
  const Patient patient;
  const nlohmann::json report = adapt(write_patient(dir.path(), patient), dir / "patient.yaml");
  ASSERT_TRUE(report.is_object());
  EXPECT_EQ(report["side"]["patient"], "right");
  EXPECT_FALSE(report["side"]["mirrored"].get<bool>());
  std::string which;
  EXPECT_LT(worst_surface_point(report, patient, which), 1.0 * kMm) << which;
  for (const char* name : kBones) {
    SCOPED_TRACE(name);
    const nlohmann::json& b = report["bones"][name];
    EXPECT_LT(b["residuals_mm"]["template_to_patient"]["p95"].get<double>(), 0.3);
    EXPECT_GT(b["scale"].get<double>(), 0.95);  // the volume grows by 0.85 * 1.2 * 1.05 = 1.07
    EXPECT_NEAR(b["volume_ratio"].get<double>(), 1.071, 0.01);
  }
  // The forearm seated where the deformation put it: its articular landmarks in the humerus'
  // frame, against the truth carried into that frame.
  const sim::JointSpec adapted = pipeline::load_joint_spec(dir / "patient.yaml");
  // The sample's shaped cartilage turns about the axis fitted to its own trochlea: the patient's
  // is fitted to the patient's bones (the report says so).
  int refitted = 0;
  for (const sim::BoneSpec& b : adapted.anatomy.bones)
    if (bone_spec(b.name).conforming.axis == sim::ConformingCartilage::Axis::given) {
      SCOPED_TRACE(b.name);
      ++refitted;
      EXPECT_TRUE(b.conforming.enabled);
      EXPECT_EQ(b.conforming.axis, sim::ConformingCartilage::Axis::fit);
      EXPECT_TRUE(report["bones"][b.name].contains("conforming_cartilage_axis")) << report["bones"][b.name].dump().substr(0, 300);
    }
  EXPECT_EQ(refitted, 2);  // the ulna and the radius
  const Eigen::Isometry3d humerus_from_scan = frame(report["bones"]["humerus"]["body_frame_in_input"]).inverse() * patient.scanner("humerus");
  for (const auto& [bone, landmark] : std::vector<std::pair<std::string, std::string>>{{"ulna", "olecranon"}, {"radius", "radial_head_centre"}}) {
    SCOPED_TRACE(landmark);
    const sim::BoneSpec* b = nullptr;
    for (const sim::BoneSpec& c : adapted.anatomy.bones)
      if (c.name == bone) b = &c;
    ASSERT_NE(b, nullptr);
    const Eigen::Vector3d there = b->X_WB * b->landmarks_B.at(landmark);
    const Eigen::Vector3d truth = humerus_from_scan * patient.deform(bone_spec(bone).X_WB * bone_spec(bone).landmarks_B.at(landmark));
    EXPECT_LT((there - truth).norm(), 1.0 * kMm);  // seated by the gaps the template had, which the deformation scales
  }
  // The articular regions on the right surface: the template's articular vertices, where the
  // deformation took them, fall in the adapted spec's regions.
  for (const sim::BoneSpec& b : adapted.anatomy.bones) {
    if (b.articular.spheres.empty()) continue;
    SCOPED_TRACE(b.name);
    const Eigen::Isometry3d body_from_scan = frame(report["bones"][b.name]["body_frame_in_input"]).inverse();
    const TriMesh& m = template_mesh(b.name);
    int inside = 0, total = 0;
    for (Eigen::Index v = 0; v < m.num_vertices(); ++v) {
      const Eigen::Vector3d p = m.V.row(v).transpose();
      if (!bone_spec(b.name).articular.contains(p)) continue;
      ++total;
      inside += b.articular.contains(body_from_scan * patient.truth(bone_spec(b.name), p));
    }
    ASSERT_GT(total, 50);
    EXPECT_GT(static_cast<double>(inside) / total, 0.9) << inside << " of " << total;
  }
  const Result sim = arthro("simulate " + (dir / "patient.yaml").string() + " --model equilibrium --out " + (dir / "rec").string() + " -q");
  EXPECT_EQ(sim.code, 0) << sim.out;
}

TEST(JointAdapt, a_left_arm_gets_the_template_mirrored) {
  TempDir dir;
  Patient patient;
  patient.left = true;
  const nlohmann::json report = adapt(write_patient(dir.path(), patient), dir / "left.yaml");
  ASSERT_TRUE(report.is_object());
  EXPECT_EQ(report["side"]["patient"], "left");
  EXPECT_TRUE(report["side"]["mirrored"].get<bool>());
  EXPECT_EQ(pipeline::load_joint_spec(dir / "left.yaml").anatomy.roles.side, sim::analysis::Side::left);
  // The template's points mirrored, then carried (the truth mirrors the world's Z first).
  std::string which;
  EXPECT_LT(worst_surface_point(report, patient, which), 1.0 * kMm) << which;
}

// The scans turned and moved as a whole give the same spec: registration does not depend on
// the scanner's frame. And the same scans again give the same bytes.
TEST(JointAdapt, a_turned_and_moved_patient_gives_the_same_spec_and_the_same_one_the_same_bytes) {
  TempDir dir;
  Patient patient, moved;
  moved.extra = Eigen::Translation3d(0.5, -0.2, 0.1) * Eigen::AngleAxisd(2.5, Eigen::Vector3d(0.2, 1.0, -0.4).normalized());
  std::map<std::string, nlohmann::json> reports;
  for (const auto& [name, p] : std::vector<std::pair<std::string, Patient>>{{"a", patient}, {"b", moved}, {"again", patient}}) {
    fs::create_directories(dir / name);
    reports[name] = adapt(write_patient(dir / name, p), dir / name / "patient.yaml", " --faces 2000 -q");
    ASSERT_TRUE(reports[name].is_object());
  }
  const sim::JointSpec a = pipeline::load_joint_spec(dir / "a" / "patient.yaml"), b = pipeline::load_joint_spec(dir / "b" / "patient.yaml");
  for (std::size_t i = 0; i < a.anatomy.bones.size(); ++i) {
    SCOPED_TRACE(a.anatomy.bones[i].name);
    EXPECT_LT((a.anatomy.bones[i].X_WB.translation() - b.anatomy.bones[i].X_WB.translation()).norm(), 0.01 * kMm);
    EXPECT_LT(Eigen::AngleAxisd(a.anatomy.bones[i].X_WB.linear().transpose() * b.anatomy.bones[i].X_WB.linear()).angle(), 1e-4);
    for (const auto& [landmark, p] : a.anatomy.bones[i].landmarks_B) EXPECT_LT((p - b.anatomy.bones[i].landmarks_B.at(landmark)).norm(), 0.01 * kMm) << landmark;
  }
  for (std::size_t i = 0; i < a.anatomy.tissues.size(); ++i) {
    EXPECT_LT((a.anatomy.tissues[i].origin.p_B - b.anatomy.tissues[i].origin.p_B).norm(), 0.01 * kMm) << a.anatomy.tissues[i].name;
    EXPECT_LT((a.anatomy.tissues[i].insertion.p_B - b.anatomy.tissues[i].insertion.p_B).norm(), 0.01 * kMm) << a.anatomy.tissues[i].name;
  }
  // The same inputs give the same bytes.
  for (const std::string file : {"patient.yaml", "patient.humerus.stl", "patient.ulna.stl", "patient.radius.stl"}) {
    const std::string a_bytes = read_bytes(dir / "a" / file);
    EXPECT_FALSE(a_bytes.empty()) << file;
    EXPECT_EQ(a_bytes, read_bytes(dir / "again" / file)) << file;
  }
  // The body frames in the scans differ by the motion.
  for (const char* name : kBones) {
    const Eigen::Isometry3d fa = frame(reports["a"]["bones"][name]["body_frame_in_input"]), fb = frame(reports["b"]["bones"][name]["body_frame_in_input"]);
    EXPECT_LT((moved.extra * fa.translation() - fb.translation()).norm(), 0.01 * kMm) << name;
  }
}

// Another model's bones (samples/patient2: not a deformed copy of the sample): every bone fits
// within the default bounds (the radius only once the registration's cubic stage, which folds
// it, gives way to the quadratic), and the equilibrium model's passive sweep runs on the
// adapted joint without a guard trip. (Since the sample's isometric ligaments moved onto its
// cartilage axis the sweep's first pose stalls at 1.46e-6 N of residual force, the rounding
// floor: the equilibrium solver's floor rule solves it, docs/simulation.md.)
TEST(JointAdapt, another_models_bones_adapt_and_every_protocol_runs_in_both_models) {
  TempDir dir;
  std::string bones;
  for (const char* name : kBones) bones += std::string(" --bone ") + name + "=" + source_path(std::string("samples/patient2/truth/") + name + "_truth.stl").string();
  const nlohmann::json report = adapt(bones, dir / "patient2.yaml", "");
  ASSERT_TRUE(report.is_object());
  EXPECT_EQ(report["side"]["patient"], "right");
  for (const char* name : kBones) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(report["bones"][name]["fits"].get<bool>());
    EXPECT_GT(report["bones"][name]["min_jacobian"].get<double>(), 0.2);
  }
  EXPECT_LT(report["bones"]["ulna"]["seat"]["gap_rms_mm"]["seated"].get<double>(), report["bones"]["ulna"]["seat"]["gap_rms_mm"]["carried"].get<double>());
  // Every protocol, in both models (issue 21's target). The dynamic model's servo twisted this
  // forearm (23 deg of carrying angle) about its own axis until the ulna dislocated, 0.25 s into
  // the sweep, before its torque was taken along the dual of the flexion axis; until the
  // template's isometric ligaments were put on the patient's own cartilage axis (on_axis; the
  // lateral origin moves 7.1 mm to it) the 15 N valgus run dislocated the ulna in both models,
  // and the active run in the dynamic one.
  for (const char* model : {"equilibrium", "dynamic"})
    for (const char* protocol : {"flexion-passive", "laxity", "flexion-active"}) {
      SCOPED_TRACE(std::string(model) + " " + protocol);
      const Result run = arthro("simulate " + (dir / "patient2.yaml").string() + " --model " + model + " --protocol " + protocol + " --out " + (dir / (std::string(model) + protocol)).string() + " -q");
      EXPECT_EQ(run.code, 0) << run.out;
    }
}

// Bad inputs: a clear error, the exit code of DESIGN.md, and no file written.
TEST(JointAdapt, bad_inputs_fail_clearly_and_write_nothing) {
  TempDir dir;
  fs::create_directories(dir / "scans");
  const std::string bones = write_patient(dir / "scans", Patient());
  fs::create_directories(dir / "out");
  const std::string out = " --faces 2000 --out " + (dir / "out" / "patient.yaml").string();
  const std::string tmpl = "joint adapt " + sample_file("joint.yaml");
  const std::string humerus = (dir / "scans" / "humerus.stl").string(), ulna = (dir / "scans" / "ulna.stl").string(),
                    radius = (dir / "scans" / "radius.stl").string();
  struct Case {
    std::string args;
    int code;
    std::string says;
  };
  TriMesh open = mesh::read_mesh(radius, LengthUnit::mm);
  open.F.conservativeResize(open.F.rows() - 1, 3);
  mesh::write_mesh(dir / "scans" / "open.stl", open);
  const std::vector<Case> cases = {
      {" --bone humerus=" + humerus + " --bone ulna=" + ulna, 2, "--bone radius=MESH"},
      {bones + " --bone femur=" + ulna, 2, "no bone of that name"},
      {" --bone humerus=" + humerus + " --bone ulna=" + ulna + " --bone radius", 2, "NAME=MESH"},
      {" --bone humerus=" + humerus + " --bone ulna=" + ulna + " --bone radius=" + (dir / "scans" / "open.stl").string(), 2, "not a closed surface"},
      // Bones swapped: the registration nearly manages (the sample's humerus onto its ulna leaves
      // a p95 of 1.02 mm at 2 000 faces, at the default bound), the proportions do not.
      {" --bone humerus=" + ulna + " --bone ulna=" + humerus + " --bone radius=" + radius, 1, "times more along one axis than another (bound 1.6)"},
      {bones + " --max-p95-mm 0", 2, "--max-p95-mm"},
      {bones + " --max-anisotropy 0.5", 2, "--max-anisotropy must be in [1, 100], got 0.5"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const Result r = arthro(tmpl + c.args + out);
    EXPECT_EQ(r.code, c.code) << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << r.out;
    EXPECT_TRUE(fs::is_empty(dir / "out")) << "wrote a file";
  }
}

}  // namespace
}  // namespace arthro::test
