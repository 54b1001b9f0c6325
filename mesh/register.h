#pragma once
// Registration of one bone surface onto another: a template bone (a joint spec's, in its body
// frame) carried onto a patient's bone (a scan's reconstruction, in any position and
// orientation) by a similarity, then an affine map, then a quadratic one (a bend, a taper), then a smooth
// deformation field, each fitted
// by iterated closest points in both directions (every template sample to its nearest patient
// surface point, every patient sample to its nearest point of the deformed template). The
// field is a sum of Gaussian radial basis functions regularised by their own norm (the
// smoothness term of coherent point drift, Myronenko & Song 2010), fitted coarse to fine.
// Whatever lives on the template bone (landmarks, attachments) is carried by the same map.
//
// The start does not depend on either surface's frame: the principal axes of both are matched
// (24 turns about the long axis and its two directions), a short similarity fit run from each,
// and the best kept. A mirror image (a left bone onto a right one) is not a similarity: mirror
// the template first.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::mesh {

struct RegistrationOptions {
  int similarity_iterations = 40;
  int affine_iterations = 30;
  int quadratic_iterations = 30;  ///< 0: no quadratic stage
  int polynomial_degree = 3;      ///< of the stage after the affine one: 2 (a bend, a taper) or 3 (an S too); 1: none
  /// The deformation field's Gaussian widths, coarse to fine, as fractions of the template's
  /// bounding-box diagonal; empty: no deformation (the affine map only).
  std::vector<double> widths = {0.16, 0.08, 0.04, 0.028};
  int field_iterations = 12;  ///< per width
  /// Control points per width: about half a width apart, at most this many (more apart where
  /// that would give more).
  int max_controls = 500;
  /// Weight of the field's norm against the closest-point fit (per unit of sample weight). A
  /// stage whose Jacobian's determinant drops below 0.2 somewhere on the surface is fitted again
  /// ten times smoother, up to three times, and then left out.
  double smoothness = 0.001;
  int max_samples = 1500;  ///< per surface, for the fit (the residuals use every vertex)
  /// A stage stops when its RMS distance changes by less than this fraction in one iteration.
  double tolerance = 1e-3;
};

/// Distances [m] of one surface's vertices to the other surface.
struct SurfaceResiduals {
  double mean_m = 0.0, p95_m = 0.0, max_m = 0.0;
};

/// One stage of the deformation field: x + sum_k w_k exp(-|x - c_k|^2 / (2 width^2)).
struct DeformationStage {
  double width_m = 0.0;
  double smoothness = 0.0;  ///< what it was fitted with (RegistrationOptions::smoothness, or 10^k times it where that folded)
  std::vector<Eigen::Vector3d> centres, weights;
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const;
};

struct Registration {
  /// The similarity stage: patient = scale * rotation * template + translation.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;
  /// The affine stage that refines it: patient = linear * template + offset, then the
  /// quadratic stage's bending and tapering, quadratic * monomials((template - centre) / size)
  /// (the six monomials of degree 2: x^2, y^2, z^2, xy, yz, zx), then the field.
  Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, Eigen::Dynamic> quadratic;  ///< 3 x 6 (degree 2), 3 x 16 (degree 3) or empty
  Eigen::Vector3d quadratic_centre = Eigen::Vector3d::Zero();
  double quadratic_size = 1.0;
  std::vector<DeformationStage> field;
  /// The affine map's scale along each of its principal directions (its singular values).
  Eigen::Vector3d axis_scales = Eigen::Vector3d::Ones();
  /// The smallest determinant of the whole map's Jacobian over the template's vertices (over
  /// that of the affine map: below 0 the field folds the surface over).
  double min_jacobian = 1.0;
  int iterations = 0;        ///< closest-point iterations over every stage
  double similarity_rms_m = 0.0;  ///< RMS closest-point distance after the similarity stage
  SurfaceResiduals template_to_patient, patient_to_template;

  /// A template point [m, template frame] carried into the patient's frame.
  Eigen::Vector3d operator()(const Eigen::Vector3d& x) const;
  /// The same by the affine and quadratic stages alone (the field's input).
  Eigen::Vector3d polynomial(const Eigen::Vector3d& x) const;
  /// The degree of the polynomial stage kept, from `quadratic`'s columns (a degree that folds the
  /// surface gives way to the next lower; 1: the affine map alone).
  int polynomial_degree() const;
  /// The rigid part of the similarity stage: patient frame <- template-aligned frame.
  Eigen::Isometry3d rigid() const;
  /// The larger of the two directions' p95 and max.
  double p95_m() const;
  double max_m() const;
};

/// `from` (the template) carried onto `to` (the patient's). Both closed triangle meshes [m].
/// InputError for a mesh with fewer than 4 vertices or no volume (flat). The same as
/// refine_registration(from, to, register_affine(from, to, options), options).
Registration register_surface(const TriMesh& from, const TriMesh& to, const RegistrationOptions& options = {});

/// The start, the similarity and the affine stage alone, with the affine map's residuals (what is
/// left once size and proportions are taken out: shape). InputError as register_surface.
Registration register_affine(const TriMesh& from, const TriMesh& to, const RegistrationOptions& options = {});

/// `affine` (register_affine of the same two surfaces with the same options) carried on through
/// the polynomial stage and the deformation field, with the whole map's residuals.
Registration refine_registration(const TriMesh& from, const TriMesh& to, Registration affine, const RegistrationOptions& options = {});

/// The rigid motion that takes `from` onto `to` (paired points) in the least-squares sense
/// (Kabsch / Umeyama without scale). InputError for fewer than three pairs.
Eigen::Isometry3d fit_rigid(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to);

}  // namespace arthro::mesh
