#pragma once
// Surface reconstruction of a cleaned, oriented point cloud.
#include <string>

#include "common/progress.h"
#include "common/tri_mesh.h"

namespace arthro::mesh {

enum class ReconstructionMethod { poisson, advancing_front };

struct ReconstructConfig {
  /// poisson: watertight implicit surface, needs oriented normals, fills holes smoothly.
  /// advancing_front: interpolating, no normals needed, leaves holes open for repair.
  ReconstructionMethod method = ReconstructionMethod::poisson;
  /// Poisson solve: relative residual at which the conjugate-gradient solver stops.
  double solver_tolerance = 1e-6;
  /// Poisson contouring: minimum triangle angle [rad].
  double angle_rad = 20.0 * 3.14159265358979323846 / 180.0;
  /// Poisson contouring: maximum triangle circumradius, in multiples of the point spacing.
  double radius_spacings = 30.0;
  /// Poisson contouring: maximum surface-to-implicit-surface distance, in spacings.
  double distance_spacings = 0.17;
  /// Poisson runs on at most this many points (a seeded uniform subsample of a denser scan);
  /// the fit to the scan afterwards uses every point, so dense scans still pay off in accuracy.
  int max_poisson_points = 40000;
  /// Loop subdivision levels applied to the Poisson surface before the fit, so the fitted
  /// surface is dense enough to follow the scan between vertices (its chords are short).
  int refine_levels = 1;
  /// Fit to the scan after reconstruction: each vertex moves onto a local quadric (jet) fitted
  /// to up to this many nearest scan points (0 disables). Removes the smoothing bias of Poisson.
  int fit_neighbors = 48;
  /// Vertices farther than this many spacings from the scan (in holes) are not fitted.
  double fit_max_distance_spacings = 2.0;
  /// A fit that would move a vertex farther than this many spacings is not applied.
  double fit_max_offset_spacings = 0.5;
  /// Where a vertex's fit leaves an RMS residual above this multiple of the scan's median one
  /// (the surface bends faster than a quadric over the whole neighbourhood follows: a ridge, a
  /// crease), it is fitted again with half the points, down to 12.
  double fit_refit_residual = 1.5;
  /// Where a cubic height field over a vertex's points leaves an RMS residual at most this
  /// fraction of the quadric's, the vertex takes the cubic (its curvature changes across the
  /// neighbourhood: a ridge, a crest); 0 = quadrics only.
  double fit_cubic_residual = 0.9;

  template <class Visitor>
  void visit(Visitor& v) {
    v.choice("method", method, {{"poisson", ReconstructionMethod::poisson}, {"advancing_front", ReconstructionMethod::advancing_front}},
             "reconstruction algorithm");
    v("solver_tolerance", solver_tolerance, "Poisson: relative residual at which the linear solver stops", 1e-14, 1e-2);
    v.angle("angle_deg", angle_rad, "Poisson: minimum triangle angle", 1.0, 30.0);
    v("radius_spacings", radius_spacings, "Poisson: maximum triangle radius, in point spacings", 0.5, 1000.0);
    v("distance_spacings", distance_spacings, "Poisson: maximum distance to the implicit surface, in point spacings", 0.01, 10.0);
    v("max_poisson_points", max_poisson_points, "Poisson runs on a seeded subsample of at most this many points", 1000, 100000000);
    v("refine_levels", refine_levels, "Loop subdivision levels before the fit to the scan", 0, 3);
    v("fit_neighbors", fit_neighbors, "scan points per local quadric fit after reconstruction (0 = off)", 0, 500);
    v("fit_max_distance_spacings", fit_max_distance_spacings, "vertices farther from the scan than this (in spacings of the points Poisson used) keep their place", 0.1, 100.0);
    v("fit_max_offset_spacings", fit_max_offset_spacings, "fits that would move a vertex farther than this (in spacings) are not applied", 0.01, 10.0);
    v("fit_refit_residual", fit_refit_residual, "vertices whose fit residual exceeds this multiple of the scan's median one are fitted again with half the points, down to 12", 1.0, 100.0);
    v("fit_cubic_residual", fit_cubic_residual, "vertices whose cubic fit leaves at most this fraction of the quadric's residual take the cubic (0 = quadrics only)", 0.0, 1.0);
  }
};

/// Reconstructs a surface from a point cloud with normals (`poisson`) or without
/// (`advancing_front`). The refine and fit settings are applied by scan_to_surface. `spacing_m` is the cloud's average spacing (see average_spacing).
/// Throws ProcessError when the method yields no surface (too few points for the detail
/// asked, or normals that do not enclose a volume), saying what to change.
TriMesh reconstruct_surface(const PointCloud& cloud, double spacing_m, const ReconstructConfig& config, Progress& progress);

/// Moves each vertex of `mesh` along its normal onto a local height field fitted (least
/// squares) to its up to `neighbors` nearest points of `cloud`: a quadric, or a cubic where the
/// cubic leaves at most `cubic_residual` of the quadric's RMS residual (0: quadrics only). Where
/// the fit's RMS residual then exceeds `refit_residual` times the median over all vertices (the
/// surface bends fast there), the quadric is fitted again with half the points, down to 12.
/// Points whose normal disagrees with the vertex normal are skipped: they are the far side of a
/// thin wall. Vertices whose nearest point is farther than `max_distance_m` (in holes), whose
/// neighbours lie all on one side (hole rims), or whose fit would move them more than
/// `max_offset_m` stay where they are. Returns the number of vertices moved.
int fit_to_points(TriMesh& mesh, const PointCloud& cloud, int neighbors, double max_distance_m, double max_offset_m, double refit_residual,
                  double cubic_residual);

}  // namespace arthro::mesh
