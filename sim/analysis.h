#pragma once
// Kinematics measured on a simulated (or tracked) motion, as a biomechanist measures it: joint
// angles by the Grood–Suntay joint coordinate system, the centre of rotation four ways, moment
// arms, laxity and range of motion. Pure functions of poses and lengths; no engine here.
//
// Frames: A is the proximal bone's anatomical frame (for the elbow the humerus: origin at the
// epicondyle midpoint, Y up the shaft, Z to the right, X = Y x Z anterior; ISB, Wu et al. 2005).
// D is the distal bone's body frame, F its anatomical frame. X_AD is the pose of D in A.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace arthro::sim::analysis {

enum class Side { right, left };

/// The humerus anatomical frame in its body frame (X_BA) from the medial and lateral
/// epicondyles and the humeral head centre (all in the body frame B). ISB: origin midway
/// between the epicondyles, Y towards the head centre, Z perpendicular to Y in the plane of Y
/// and the epicondyles pointing to the right, X = Y x Z. Throws InputError when the points are
/// collinear or coincide.
Eigen::Isometry3d humerus_frame(const Eigen::Vector3d& p_B_medial_epicondyle, const Eigen::Vector3d& p_B_lateral_epicondyle,
                                const Eigen::Vector3d& p_B_head_centre, Side side);

/// The forearm anatomical frame in the ulna's body frame (X_BF): origin at the ulnar styloid,
/// Y towards the elbow centre (the epicondyle midpoint carried by the ulna), X perpendicular to
/// the plane of the styloids and the elbow centre pointing anterior (in supination), Z = X x Y.
/// The radial styloid is the point carried by the ulna at the reference pose.
Eigen::Isometry3d forearm_frame(const Eigen::Vector3d& p_B_ulnar_styloid, const Eigen::Vector3d& p_B_radial_styloid,
                                const Eigen::Vector3d& p_B_elbow_centre, Side side);

/// Joint angles [rad] of the distal frame F relative to the proximal frame A.
struct JointAngles {
  double flexion = 0.0;   ///< about A's Z (e1): positive flexion, 0 = the frames' reference pose
  double valgus = 0.0;    ///< about the floating axis e2 = e3 x e1: positive valgus (DESIGN.md)
  double internal = 0.0;  ///< about F's Y (e3): positive internal rotation (pronation of the forearm)
};

/// Grood–Suntay angles from R_AF, the orientation of F in A (the Z-X-Y Cardan sequence; e1 = Z_A,
/// e3 = Y_F). Valgus and internal rotation take the side into account (ISB mirrors the left).
JointAngles joint_angles(const Eigen::Matrix3d& R_AF, Side side);

/// The rotation R_AF with the given angles: the inverse of joint_angles.
Eigen::Matrix3d rotation_from_angles(const JointAngles& angles, Side side);

/// Pronation (positive) of the radius about the forearm axis Y_F: the angle from p_F_reference
/// (where the ulna carried the radial styloid at the start) to the radial styloid now
/// (p_W_styloid), both projected on the forearm frame's XZ plane.
double pronation_angle(const Eigen::Isometry3d& X_WF, const Eigen::Vector3d& p_W_styloid, const Eigen::Vector3d& p_F_reference, Side side);
/// d(pronation_angle)/d(p_W_styloid), world frame [rad/m]: along the styloid's turn about Y_F.
/// Zero for a styloid on the forearm axis (no turn to measure).
Eigen::Vector3d pronation_angle_gradient(const Eigen::Isometry3d& X_WF, const Eigen::Vector3d& p_W_styloid, const Eigen::Vector3d& p_F_reference, Side side);

/// One estimate of the centre of rotation: the point of the rotation axis (or the sphere
/// centre) nearest the origin of A, in A [m], at a flexion angle [rad].
struct CorPoint {
  double flexion = 0.0;
  Eigen::Vector3d p_A = Eigen::Vector3d::Zero();
  double radius_m = 0.0;  ///< four-point: sphere radius; velocity: |v_perp| / |w| of the tracked point
  /// Helical axes: the axis' direction (unit, the rotation's sense); zero for the other methods.
  Eigen::Vector3d axis_A = Eigen::Vector3d::Zero();
};

/// A COR path by one method, with the windows it had to skip.
struct CorPath {
  std::string method;
  std::vector<CorPoint> points;
  int skipped = 0;   ///< degenerate windows (collinear points, too little rotation)
  int planar = 0;    ///< four-point windows whose points were coplanar (circle centre used)
};

struct CorOptions {
  double window_rad = 0.1745;        ///< rotation a window spans (window fit, helical axis): 10 deg
  /// Four-point: rotation between the first and the last of the four positions. The circle
  /// through four positions of a marker on a short arc is as uncertain as the marker's noise
  /// times 8 / angle^2, so the method needs a wider span than the others: 30 deg.
  double four_point_span_rad = 0.5236;
  double min_rotation_rad = 0.0175;  ///< less rotation than this is degenerate: 1 deg
  /// Velocity method: slower frames are skipped (the screw axis of a nearly still bone is noise).
  double min_angular_speed_rad_per_s = 0.5;
  /// A singular value below this fraction of the largest marks a direction as undetermined.
  double rank_tolerance = 1e-3;
  /// Four-point: points whose out-of-plane spread is below this fraction of their in-plane
  /// spread count as coplanar. A near-planar window (the elbow's) only fixes the sphere's
  /// centre along the plane's normal by its noise, so its circle centre is used instead.
  double coplanar_tolerance = 0.1;
};

/// The thesis' four-point method (its equations 4.1–4.8): the sphere through four positions of a
/// tracked point (p_A_track, one per frame) spaced by four_point_span_rad / 3 of flexion. When the four
/// points are coplanar (a planar motion) the sphere's centre is undetermined along the plane's
/// normal and the circle centre is used (counted in `planar`); collinear points are skipped.
CorPath cor_four_point(const std::vector<double>& flexion, const std::vector<Eigen::Vector3d>& p_A_track, const CorOptions& options);

/// The thesis' velocity method (equation 4.9): the instantaneous screw axis from the angular
/// velocity w_A of the distal bone and the velocity v_A of a point p_A on it (all in A), with
/// r = |v_perp| / |w|. Frames rotating slower than min_angular_speed are skipped.
CorPath cor_velocity(const std::vector<double>& flexion, const std::vector<Eigen::Vector3d>& p_A, const std::vector<Eigen::Vector3d>& v_A,
                     const std::vector<Eigen::Vector3d>& w_A, const CorOptions& options);

/// Least-squares fit over a sliding window of poses X_AD: the point c fixed in both D and A that
/// the poses move least (a sphere centre); when the motion is a rotation about one axis, the
/// point of that axis nearest A's origin.
CorPath cor_window_fit(const std::vector<double>& flexion, const std::vector<Eigen::Isometry3d>& X_AD, const CorOptions& options);

/// Finite helical axis between frames window_rad of flexion apart: the point of the screw axis
/// of X_AD(j) X_AD(i)^-1 nearest A's origin, at the mean flexion of the pair.
CorPath cor_helical_axis(const std::vector<double>& flexion, const std::vector<Eigen::Isometry3d>& X_AD, const CorOptions& options);

/// The pose at flexion f, interpolated between the first two consecutive frames whose flexion
/// brackets it (translation linear, rotation slerped). False when no pair brackets f.
bool pose_at(const std::vector<double>& flexion, const std::vector<Eigen::Isometry3d>& X, double f, Eigen::Isometry3d& out);

/// Finite helical axes at given flexion angles: for each g of `at`, the screw axis between the
/// poses interpolated at g - window/2 and g + window/2 (translation linear, rotation slerped
/// between the two frames whose flexion brackets the angle; the first bracket along the frames).
/// Unlike cor_helical_axis, which pairs recorded frames a window apart, the path is a continuous
/// function of the poses: no pair of frames is swapped for another when the flexion changes a
/// little. Angles whose window leaves the frames' flexion range are skipped (counted).
CorPath cor_helical_axis_at(const std::vector<double>& flexion, const std::vector<Eigen::Isometry3d>& X_AD, const std::vector<double>& at,
                            double window_rad);

/// Size of a COR path: the largest distance between two of its points [m], in 3-D and in the
/// plane perpendicular to A's Z (the flexion axis; what the thesis plotted).
struct PathRange {
  double range_3d_m = 0.0;
  double range_sagittal_m = 0.0;
};
PathRange path_range(const CorPath& path);

/// How far a path's helical axes move (Bottlang et al. 2000's measures of the flexion axis):
/// rotation, the largest angle between two of the axes; translation, the largest distance
/// between the points where two of them pierce the plane through A's origin perpendicular to
/// their mean direction. Axes more than 60 deg off the mean are skipped (counted) from the
/// translation; points without an axis (the other methods) are ignored.
struct AxisMotion {
  double translation_m = 0.0, rotation_rad = 0.0;
  int axes = 0, skipped = 0;
};
AxisMotion axis_motion(const CorPath& path);

/// Moving average of poses over +-half_window frames (translations averaged; quaternions
/// sign-aligned, averaged and normalised), shrinking at the ends: the low-pass filter that
/// motion-capture data gets before the COR is estimated. half_window 0 returns X unchanged.
std::vector<Eigen::Isometry3d> smooth_poses(const std::vector<Eigen::Isometry3d>& X, int half_window);

/// The indices of the flexing part of a sweep: from `first` to the frame of largest flexion.
std::vector<std::size_t> flexing_branch(const std::vector<double>& flexion, std::size_t first);

/// A curve y(x) resampled: linear interpolation of (x, y) pairs at `at` (x need not be sorted;
/// pairs are sorted by x first). Values outside the range of x are NaN.
std::vector<double> resample(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& at);

/// Moment arm by tendon excursion: r(theta) = -dL/dtheta from a local linear fit of length L [m]
/// against flexion theta [rad] over +-half_window_rad around each angle of `at`. NaN where the
/// window holds fewer than 3 samples.
std::vector<double> moment_arm_excursion(const std::vector<double>& flexion, const std::vector<double>& length_m, const std::vector<double>& at,
                                         double half_window_rad);

/// Moment arm by perpendicular distance: the moment about the axis (through p_axis, direction
/// axis) of a unit force along u (the tissue's pull on its insertion p) = ((p - p_axis) x u) . axis.
double moment_arm_perpendicular(const Eigen::Vector3d& p, const Eigen::Vector3d& u, const Eigen::Vector3d& p_axis, const Eigen::Vector3d& axis);

/// Where a tissue's path (origin first, insertion last) crosses the joint: the first segment
/// path[k] -> path[k + 1] whose ends lie on opposite sides of the plane through the flexion axis
/// (through p_axis along `axis`) that bisects the angle between the arm (direction `arm`, from
/// the joint towards the shoulder) and the forearm (`forearm`, from the joint towards the hand).
/// Its index k, or -1 when no segment crosses (the whole path on one side: a tissue inserting at
/// the joint, or a path of fewer than two points) or the two directions coincide.
int crossing_segment(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& p_axis, const Eigen::Vector3d& axis, const Eigen::Vector3d& arm,
                     const Eigen::Vector3d& forearm);

/// The peak of a curve: the value of largest magnitude and where it is. NaN entries are ignored.
struct Peak {
  double value = 0.0;
  double at = 0.0;
  bool found = false;
};
Peak peak(const std::vector<double>& x, const std::vector<double>& y);

/// How often a curve turns back by more than `threshold` from its furthest value since it last
/// turned (a hysteresis count: noise smaller than the threshold turns nothing). A monotonic
/// curve has 0, a curve with one hump 1; an oscillation at least 2. NaN entries are ignored.
int reversals(const std::vector<double>& y, double threshold);

}  // namespace arthro::sim::analysis
