#pragma once
// The kinematic analysis of a joint's recorded runs: joint angles, COR paths, ROM and what
// limited it, valgus-varus laxity and moment arms. Reads only what a recording folder holds
// (JointMeta + runs), so `arthro analyze` works from the folder alone.
#include <map>
#include <string>
#include <vector>

#include "sim/analysis.h"
#include "sim/joint.h"
#include "sim/protocol.h"

namespace arthro::sim {

/// What the analysis needs to know about the joint that was simulated.
struct JointMeta {
  std::string joint_name;
  std::string protocol;
  analysis::Side side = analysis::Side::right;
  std::vector<std::string> bodies;
  std::vector<bool> fixed;
  std::vector<bool> bulk;  ///< a soft-tissue bulk (empty or false: a bone)
  std::vector<double> mass_kg;
  std::vector<Eigen::Vector3d> p_B_com;
  int proximal = -1, distal = -1, radius = -1;
  Eigen::Isometry3d X_PA = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_DF = Eigen::Isometry3d::Identity();
  Eigen::Vector3d p_D_track = Eigen::Vector3d::Zero();   ///< four-point marker (the ulnar styloid)
  Eigen::Vector3d p_D_centre = Eigen::Vector3d::Zero();  ///< velocity method: the joint centre carried by the distal bone
  Eigen::Vector3d p_R_radial_styloid = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_D_radial_styloid = Eigen::Vector3d::Zero();
  struct TissueMeta {
    std::string name;
    TissueKind kind = TissueKind::ligament;
    Attachment origin, insertion;
  };
  std::vector<TissueMeta> tissues;
  Eigen::Vector3d gravity_W = Eigen::Vector3d::Zero();
  double max_flexion_target_rad = 0.0;   ///< the passive servo's turning points
  double min_flexion_target_rad = 0.0;
};

JointMeta joint_meta(const Joint& joint, Protocol protocol);

struct AnalysisOptions {
  analysis::CorOptions cor;
  double grid_step_rad = 0.0174533;         ///< curves are resampled every 1 deg of flexion
  double moment_arm_half_window_rad = 0.0873;  ///< +-5 deg excursion fit
  double laxity_at_rad = 1.5708;            ///< 90 deg
  /// Laxity is also reported at each of these flexion angles inside the loaded sweeps' range:
  /// 30, 60, 90 and 120 deg.
  std::vector<double> laxity_report_rad{0.5235988, 1.0471976, 1.5707963, 2.0943951};
  /// Moving-average window over the moving bones' poses before anything is measured (the
  /// low-pass filter of motion capture; contact makes the simulated motion jitter). 0: raw.
  double smoothing_s = 0.05;
};

/// The run with its moving bones' poses smoothed over +-window/2 and their velocities
/// recomputed by central differences (sim/analysis.h smooth_poses).
Run smoothed(const JointMeta& meta, const Run& run, double window_s);

/// Angles of one run, per recorded frame [rad].
struct RunAngles {
  std::vector<double> time_s, flexion, valgus, internal, pronation;
  std::vector<std::size_t> flexing;  ///< frames of the flexing branch (after settling, to the top)
};

RunAngles run_angles(const JointMeta& meta, const Run& run);

struct RomResult {
  double extension_rad = 0.0, flexion_rad = 0.0;
  /// What holds one end of the range: moments about the flexion axis on the moving bones [N m].
  struct End {
    /// "tissue", "bone contact", "soft-tissue bulk", "not reached (servo target)" or
    /// "active motion (no servo)".
    std::string limited_by;
    double tissue_moment_Nm = 0.0;
    double contact_moment_Nm = 0.0;  ///< all contact, the bulks' included (static balance)
    double bulk_moment_Nm = 0.0;     ///< the soft-tissue bulks' contact alone (recorded forces)
    std::string tissue;              ///< the one tissue resisting most ("" if none)
    double largest_tissue_moment_Nm = 0.0;
  };
  End flexion, extension;
};

struct MomentArmCurve {
  std::string muscle;
  std::vector<double> flexion;           ///< grid [rad]
  std::vector<double> excursion_m;       ///< -dL/dtheta
  std::vector<double> perpendicular_m;   ///< line of action to the flexion axis
  analysis::Peak excursion_peak, perpendicular_peak;
};

struct LaxityCurve {
  double load_N = 0.0;                   ///< magnitude
  std::vector<double> flexion;           ///< grid [rad]
  std::vector<double> valgus_rad;        ///< valgus-loaded minus unloaded valgus angle
  std::vector<double> varus_rad;         ///< varus-loaded minus unloaded (negative: varus opening)
  double valgus_at_rad = 0.0, varus_at_rad = 0.0;  ///< at options.laxity_at_rad
  /// Mean one-sided laxity at that angle: (valgus - varus) / 2.
  double at_rad = 0.0;
  /// The same at each of options.laxity_report_rad inside the curve's range.
  struct At {
    double flexion_rad = 0.0, valgus_rad = 0.0, varus_rad = 0.0, mean_rad = 0.0;
  };
  std::vector<At> at_angles;
};

struct JointReport {
  std::map<std::string, RunAngles> angles;   ///< by run name
  std::string reference_run;                 ///< the unloaded sweep the curves come from
  RomResult rom;
  double valgus_range_rad = 0.0;             ///< unloaded, over the flexing branch
  /// Its turns back by more than 0.5 deg along the branch (analysis::reversals): 0 or 1 for a
  /// smooth curve, 2 or more for an oscillation.
  int valgus_reversals = 0;
  /// Unloaded, over the flexing branch: the range of the forearm's turn about its own long axis
  /// (the joint angles' internal-external angle). A hinge-like seat keeps it to a few degrees.
  double internal_range_rad = 0.0;
  /// The unloaded valgus angle at the ROM's extension end: the carrying angle.
  double carrying_angle_rad = 0.0;
  /// Motion of the finite helical axes of the flexing branch (the helical_axis path).
  analysis::AxisMotion flexion_axis;
  std::vector<analysis::CorPath> cor;        ///< four_point, velocity, window_fit, helical_axis
  std::vector<analysis::PathRange> cor_range;
  std::vector<MomentArmCurve> moment_arms;
  std::vector<LaxityCurve> laxity;
  double max_penetration_m = 0.0;            ///< deepest bone-bone contact over all runs
  std::string max_penetration_where;
};

/// Throws InputError when the runs are not what the analysis needs (no run with motion).
JointReport analyze_joint(const JointMeta& meta, const std::vector<Run>& runs, const AnalysisOptions& options);

}  // namespace arthro::sim
