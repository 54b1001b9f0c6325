#pragma once
// The implant objective: parameter vector → implant → installed on the resected bone → the
// implanted joint built and put through its protocols → kinematics → cost terms against the
// native joint's. What the optimiser minimises and the sensitivity study varies.
#include <Eigen/Core>
#include <atomic>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/progress.h"
#include "common/tri_mesh.h"
#include "mesh/implant/family.h"
#include "mesh/implant/install.h"
#include "optimize/optimizer.h"
#include "sim/joint.h"
#include "sim/joint_analysis.h"

namespace arthro::optimize {

/// The kinematics a joint is judged by, from one simulation of its protocols.
struct JointMeasure {
  /// Helical-axis COR path on the flexing branch at every whole degree, by flexion: axes between
  /// the poses interpolated window/2 either side (sim::analysis::cor_helical_axis_at).
  std::vector<double> cor_flexion_rad;
  std::vector<Eigen::Vector3d> cor_A;         ///< ... in the proximal anatomical frame [m]
  double extension_rad = 0.0, flexion_rad = 0.0;  ///< ROM
  double valgus_range_rad = 0.0;
  double laxity_30_rad = std::numeric_limits<double>::quiet_NaN();  ///< mean one-sided laxity (laxity protocol only)
  double laxity_90_rad = std::numeric_limits<double>::quiet_NaN();
  double peak_contact_force_N = 0.0;          ///< largest summed bone-bone contact force of a frame
  double max_penetration_m = 0.0;
  double simulated_s = 0.0;
  std::vector<double> slack_length_m;         ///< per tissue of the spec, as built
  /// Curves for the native vs implanted comparison: valgus-varus angle over the flexing branch
  /// (every recorded frame) and each muscle's excursion moment arm on the 1 deg grid.
  std::vector<double> valgus_flexion_rad, valgus_rad;
  struct MomentArm {
    std::string muscle;
    std::vector<double> flexion_rad, moment_arm_m;
  };
  std::vector<MomentArm> moment_arms;
  /// Tracking: the distal bone's pose in the proximal anatomical frame at every whole degree of
  /// the flexing branch (poses interpolated at exact angles), for the pose-matching terms.
  struct Track {
    std::string bone;
    std::vector<Eigen::Isometry3d> X_AB;
  };
  std::vector<double> track_flexion_rad;
  std::vector<Track> tracks;
  Eigen::Vector3d centre_A = Eigen::Vector3d::Zero();  ///< the joint centre in the proximal anatomical frame
};

/// Builds the joint, runs the passive sweep (or, with `laxity_load_N` > 0, the laxity protocol
/// at that load, whose unloaded run is the passive sweep) and measures it. ProcessError from the
/// builder or the engine's guard passes through.
/// `cor_window_rad`: the rotation each finite helical axis spans (longer windows average out
/// the contact jitter).
/// `recording`, when given, receives the simulated runs (a recording folder's content: the
/// report's motion playback).
struct JointRecording {
  sim::JointMeta meta;
  std::vector<sim::Run> runs;
};
JointMeasure measure_joint(const sim::JointSpec& spec, double laxity_load_N, Progress& progress, double cor_window_rad = 0.1745,
                           JointRecording* recording = nullptr);
/// The measure of runs already simulated on `joint` (measure_joint without building or
/// simulating: for a joint whose model was changed after building).
JointMeasure measure_runs(const sim::Joint& joint, sim::Protocol protocol, const std::vector<sim::Run>& runs, double cor_window_rad);

/// RMS distance [m] between two COR paths at matched flexion angles (both interpolated every
/// `step_rad` over the flexion range they share less `trim_rad` at each end, where the motion
/// starts and turns and the axis is ill-defined). ProcessError when that leaves less than
/// `min_overlap_rad`.
double cor_path_rms(const std::vector<double>& flexion_a, const std::vector<Eigen::Vector3d>& path_a, const std::vector<double>& flexion_b,
                    const std::vector<Eigen::Vector3d>& path_b, double step_rad, double min_overlap_rad, double trim_rad = 0.0);

/// How far two joints' moving bones track apart at matched flexion (both tracks interpolated every
/// `step_rad` over the flexion they share): the RMS over bones and angles of the distance between
/// the positions of the bone point that sits at the joint centre in `reference`'s first tracked
/// pose [m], and of the angle between the bones' orientations [rad]. Bones are matched by name.
/// `trim_rad` is left out at each end of the shared range (as for the COR path: where the sweep
/// starts and where the bony stop ends it). ProcessError when a bone of `reference` has no track
/// in `other`, or when they share less than `min_overlap_rad` after trimming.
struct TrackingRms {
  double position_m = 0.0, angle_rad = 0.0;
};
TrackingRms tracking_rms(const JointMeasure& reference, const JointMeasure& other, double step_rad, double min_overlap_rad, double trim_rad = 0.0);

struct CostWeights {
  double cor_rms_per_mm = 1.0;
  /// Pose matching beyond the COR path (tracking_rms): the distal bone's position at the joint
  /// and its orientation, which the COR path does not see (a forearm turning about the same axis
  /// but seated deeper, or tilted).
  double tracking_rms_per_mm = 0.0;
  double orientation_rms_per_deg = 0.0;
  double rom_deficit_per_deg = 0.05;
  double laxity_per_deg = 0.0;       ///< > 0 runs the laxity protocol (three sweeps instead of one)
  double penetration_per_mm = 1.0;
};

struct ObjectiveSettings {
  std::string family = "distal_humerus";
  std::string bone;                    ///< the bone the implant is installed on (empty: the joint's proximal bone)
  std::vector<std::string> free;       ///< parameters varied (empty: all)
  /// Narrower bounds for some parameters (name → {lower, upper}, the family's units), inside the
  /// family's: the optimiser's box and the sensitivity factors' ranges.
  std::map<std::string, std::pair<double, double>> bounds;
  double edge_m = 1.0e-3;              ///< implant mesh resolution while optimising
  CostWeights weights;
  double laxity_load_N = 7.0;
  bool measure_laxity = false;         ///< run the laxity protocol even when laxity_per_deg is 0 (sensitivity outputs)
  double laxity_low_rad = 0.0209;      ///< band 2.7 ± 1.5 deg
  double laxity_high_rad = 0.0733;
  double penetration_allowance_m = 1.0e-3;  ///< deeper bone-bone contact than this is penalised
  double cor_step_rad = 0.0873;        ///< matched flexion every 5 deg
  double min_overlap_rad = 0.7854;     ///< the paths must share 45 deg of flexion (after trimming)
  double cor_trim_rad = 0.2618;        ///< 15 deg left out at each end of the shared range
  double cor_window_rad = 0.3491;      ///< helical axes over 20 deg of rotation
  std::vector<double> explicit_rom_rad;  ///< {extension, flexion}: a ROM target instead of the native ROM
  /// Seating: when the implanted bone would overlap a moving bone at the initial pose, the
  /// moving bones are moved together distally (along the implant's -y) by the least distance
  /// that leaves this clearance, at most max_seat_m (more: the evaluation fails).
  double seat_clearance_m = 0.2e-3;
  double max_seat_m = 5e-3;
};

/// The native joint's kinematics the implanted joint must reproduce.
struct Targets {
  JointMeasure native;
};

class ImplantObjective {
 public:
  /// `native` is the joint spec as read (its bone meshes loaded here once); `placement` puts the
  /// family frame on the bone (from a fit or the spec's joint centre). InputError for an
  /// unknown family, bone or free parameter.
  ImplantObjective(const sim::JointSpec& native, const mesh::implant::Placement& placement, const ObjectiveSettings& settings,
                   const Targets& targets, const std::vector<double>& fixed_values);

  const mesh::implant::Family& family() const { return *family_; }
  const std::vector<int>& free() const { return free_; }
  /// All parameter values with the free ones set from x.
  std::vector<double> values(const std::vector<double>& x) const;
  /// The free parameters' box: the family's bounds, narrowed by settings.bounds.
  struct Box {
    std::vector<double> lower, upper;
  };
  Box bounds() const;
  std::vector<double> start() const;  ///< the free parameters' fixed_values

  /// The implanted joint's spec for a full parameter set (the implanted bone in memory).
  /// Tissues keep the native joint's slack lengths. `seat_m` receives the seating distance.
  sim::JointSpec implanted_spec(const std::vector<double>& values, mesh::implant::Installation* installation = nullptr,
                                double* seat_m = nullptr) const;
  /// The implanted joint's measure for a full parameter set; `seat_m` as above.
  JointMeasure measure(const std::vector<double>& values, double* seat_m = nullptr) const;
  /// Cost terms of a measure: cor_rms_mm, rom_deficit_deg, laxity_excess_deg,
  /// penetration_excess_mm, and the weighted sum `cost`.
  std::map<std::string, double> terms(const JointMeasure& m) const;
  /// The cost terms as a residual vector for least squares (optimize.algorithm
  /// levenberg_marquardt), each block weighted so that its squares sum to the square of its
  /// weighted cost term: the COR path's and the tracked ulna's differences from the native at
  /// every `cor_step_rad` over the native's flexing range less `cor_trim_rad` at each end (3
  /// components each, in mm; the orientation as the rotation vector between the two, in deg;
  /// the implanted joint's curves held at their ends beyond its own range, so the vector's
  /// length is fixed), then the ROM deficit, laxity excess and penetration excess. Zero weights
  /// drop their blocks. `terms` are terms(m), whose excesses end the vector.
  std::vector<double> residuals(const JointMeasure& m, const std::map<std::string, double>& terms) const;
  /// One evaluation of the free parameters x (throws when the implant or simulation fails; the
  /// optimiser penalises that).
  Evaluation operator()(const std::vector<double>& x) const;

  /// How the evaluations so far installed the implant: how many on the bone's part near it
  /// (split once, mesh::implant::RegionInstaller) and how many on the whole bone, and the split
  /// itself ("split: ..." or, when none was made, "whole bone: " and why).
  struct Installs {
    int in_region = 0;
    int whole_bone = 0;
    std::string region;
  };
  Installs installs() const;

  const ObjectiveSettings& settings() const { return settings_; }
  const Targets& targets() const { return targets_; }
  const mesh::implant::Placement& placement() const { return placement_; }
  int bone_index() const { return bone_; }

 private:
  sim::JointSpec native_;
  mesh::implant::Placement placement_;
  ObjectiveSettings settings_;
  Targets targets_;
  std::vector<double> fixed_;
  const mesh::implant::Family* family_ = nullptr;
  std::vector<int> free_;
  int bone_ = -1;
  std::shared_ptr<const TriMesh> bone_mesh_;
  /// The bone split once around the start implant's reach: each evaluation's booleans run on
  /// the part near the implant (null when the start values are not a valid implant or the bone
  /// cannot be split: then evaluations install on the whole bone).
  std::shared_ptr<const mesh::implant::RegionInstaller> installer_;
  std::string region_;  ///< Installs::region
  struct Tally {
    std::atomic<int> in_region{0}, whole_bone{0};
  };
  std::shared_ptr<Tally> tally_ = std::make_shared<Tally>();  ///< shared by copies, counted from every thread
  Eigen::MatrixX3d moving_points_P_;  ///< moving bones' vertices near the joint, in the implanted bone's frame
};

}  // namespace arthro::optimize
