// Registration of a template bone onto a patient's: patients made from the sample's humerus by a
// known smooth deformation, so where every template point belongs on them is known.
#include "mesh/register.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "mesh/decimate.h"
#include "mesh/mesh_io.h"
#include "common/progress.h"
#include "support/temp_dir.h"

namespace arthro::mesh {
namespace {

constexpr double kMm = 1e-3;

const TriMesh& humerus() {
  static const TriMesh m = [] {
    TriMesh full = read_mesh(test::source_path("samples/elbow/truth/humerus_truth.stl"), LengthUnit::mm);
    DecimateConfig c;
    c.target_faces = 3000;
    Progress progress;
    return decimate(full, c, progress).mesh;
  }();
  return m;
}

// The sample's own landmarks and attachments on the humerus [m] (samples/elbow/joint.yaml).
std::vector<Eigen::Vector3d> humerus_points() {
  return {Eigen::Vector3d(-1.2, -282.7, -42.4) * kMm, Eigen::Vector3d(0.8, -282.6, 18.9) * kMm,   // epicondyles
          Eigen::Vector3d(2.7, -290.4, -38.5) * kMm,  Eigen::Vector3d(6.3, -287.3, 17.4) * kMm,    // collateral origins
          Eigen::Vector3d(4.5, -289.0, -12.3) * kMm,  Eigen::Vector3d(22.8, -175.4, -6.3) * kMm};  // joint centre, biceps origin
}

// A patient: the template scaled 0.85-1.2 per axis, bent in two planes, then turned and moved.
struct Deformation {
  Eigen::Vector3d scale{0.85, 1.2, 1.05};
  double bend_per_m = 0.35;  // anterior shift b (y - y0)^2: about 8 mm over the humerus' 300 mm
  double twist_m = 0.004;    // a medio-lateral S of 4 mm
  Eigen::Isometry3d motion = Eigen::Translation3d(0.12, -0.05, 0.03) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized());
  Eigen::Vector3d operator()(const Eigen::Vector3d& x) const {
    Eigen::Vector3d y = scale.asDiagonal() * x;
    const double dy = x.y() + 0.15;
    y.x() += bend_per_m * dy * dy;
    y.z() += twist_m * std::sin(M_PI * dy / 0.3);  // a bend no polynomial of degree 2 makes
    return motion * y;
  }
  TriMesh apply(const TriMesh& m) const {
    TriMesh out = m;
    for (Eigen::Index v = 0; v < m.num_vertices(); ++v) out.V.row(v) = (*this)(m.V.row(v).transpose()).transpose();
    return out;
  }
};

TEST(Register, a_deformed_humerus_carries_the_landmarks_within_a_millimetre) {
  const Deformation truth;
  const TriMesh patient = truth.apply(humerus());
  const Registration reg = register_surface(humerus(), patient);
  EXPECT_LT(reg.template_to_patient.mean_m, 0.1 * kMm);
  EXPECT_LT(reg.p95_m(), 0.5 * kMm);
  EXPECT_GT(reg.min_jacobian, 0.0);
  double worst = 0.0;
  for (const Eigen::Vector3d& p : humerus_points()) worst = std::max(worst, (reg(p) - truth(p)).norm());
  EXPECT_LT(worst, 1.0 * kMm);
  std::cout << "similarity rms " << reg.similarity_rms_m / kMm << " mm, residual mean " << reg.template_to_patient.mean_m / kMm << " p95 "
            << reg.p95_m() / kMm << " max " << reg.max_m() / kMm << " mm; worst landmark " << worst / kMm << " mm; iterations " << reg.iterations
            << "; scales " << reg.axis_scales.transpose() << "\n";
}

// The same map in two steps (joint adapt decides the side on the affine stage, then carries the
// chosen side's on): the affine stage alone leaves the bend, its refinement is the whole map. On a
// coarser humerus and fewer samples than the default, to be quick under the sanitizers.
TEST(Register, the_affine_stage_refined_is_the_whole_registration) {
  TriMesh coarse;
  {
    DecimateConfig c;
    c.target_faces = 800;
    Progress progress;
    coarse = decimate(humerus(), c, progress).mesh;
  }
  const Deformation truth;
  const TriMesh patient = truth.apply(coarse);
  RegistrationOptions o;
  o.max_samples = 400;
  o.widths = {0.16, 0.08};
  const Registration whole = register_surface(coarse, patient, o), affine = register_affine(coarse, patient, o);
  EXPECT_GT(affine.template_to_patient.mean_m, 2 * whole.template_to_patient.mean_m);
  EXPECT_TRUE(affine.field.empty());
  const Registration refined = refine_registration(coarse, patient, affine, o);
  for (const Eigen::Vector3d& p : humerus_points()) EXPECT_EQ(refined(p), whole(p));
  EXPECT_EQ(refined.iterations, whole.iterations);
  EXPECT_EQ(refined.template_to_patient.p95_m, whole.template_to_patient.p95_m);
}

// The registration does not depend on the patient's frame: the same patient turned and moved
// carries every point to the same place, turned and moved.
TEST(Register, a_moved_patient_gives_the_same_map_moved) {
  const Deformation truth;
  const TriMesh patient = truth.apply(humerus());
  const Eigen::Isometry3d motion = Eigen::Translation3d(-0.3, 0.2, 0.1) * Eigen::AngleAxisd(2.1, Eigen::Vector3d(-0.3, 0.4, 1.0).normalized());
  TriMesh moved = patient;
  for (Eigen::Index v = 0; v < moved.num_vertices(); ++v) moved.V.row(v) = (motion * patient.V.row(v).transpose()).transpose();
  const Registration a = register_surface(humerus(), patient), b = register_surface(humerus(), moved);
  for (const Eigen::Vector3d& p : humerus_points()) EXPECT_LT((b(p) - motion * a(p)).norm(), 0.02 * kMm);
  EXPECT_NEAR(a.scale, b.scale, 1e-4);
}

TEST(Register, a_flat_or_tiny_mesh_is_refused) {
  TriMesh flat;
  flat.V.resize(4, 3);
  flat.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
  flat.F.resize(4, 3);
  flat.F << 0, 1, 2, 1, 3, 2, 0, 2, 1, 1, 2, 3;
  EXPECT_THROW(register_surface(humerus(), flat), InputError);
  TriMesh tiny;
  EXPECT_THROW(register_surface(tiny, humerus()), InputError);
}

}  // namespace
}  // namespace arthro::mesh
