#pragma once
// A joint as the engineer describes it (JointSpec: bones, landmarks, cartilage, ligaments,
// muscles, protocols; read from YAML by pipeline/) and the physics model built from it (Joint).
// Nothing here assumes the elbow beyond the names of the landmarks the analysis uses.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/progress.h"
#include "common/units.h"
#include "mesh/implant/install.h"
#include "mesh/signed_distance.h"
#include "sim/analysis.h"
#include "sim/contact_law.h"
#include "sim/model.h"
#include "sim/state.h"

namespace arthro::sim {

/// A region of a bone given by spheres in its body frame [m]: where it can touch another bone.
struct ContactRegion {
  std::vector<std::pair<Eigen::Vector3d, double>> spheres;  ///< centre, radius
  bool contains(const Eigen::Vector3d& p_B) const;
};

/// An axis [m] (the world frame unless said otherwise).
struct FlexionAxis {
  Eigen::Vector3d point = Eigen::Vector3d::Zero(), direction = Eigen::Vector3d::UnitZ();
};

/// A moving bone's articular cartilage shaped to the bones it meets (sim/cartilage.h): over the
/// articular region, where a partner's surface stays congruent as the forearm turns about the
/// flexion axis through `flexion_rad`, the layer is as thick as leaves `clearance_m` between the
/// two cartilage surfaces at the closest approach of the arc, within [min_m, max_m]; elsewhere
/// it keeps the bone's cartilage_m.
struct ConformingCartilage {
  bool enabled = false;
  double clearance_m = 0.2e-3;
  double min_m = 0.4e-3, max_m = 2.0e-3;
  double flexion_lo_rad = 0.0, flexion_hi_rad = 2.443;  ///< the arc (absolute flexion): 0-140 deg
  double step_rad = 0.0873;                             ///< 5 deg between the arc's poses
  /// A vertex counts as articulating with a partner when the partner's distance over the arc
  /// varies by no more than this (a surface that turns under it, not a fossa it swings into).
  double congruence_m = 1.0e-3;
  /// What the arc turns about: the axis fitted to the partner's surface (sim/cartilage.h), the
  /// proximal frame's Z through the joint centre, or the axis `axis_P` the spec gives.
  enum class Axis { fit, frame, given };
  Axis axis = Axis::fit;
  FlexionAxis axis_P;  ///< Axis::given: in the proximal bone's body frame [m]
  /// Where the bones come closer over the arc than the thinnest layer allows, cut the bone back
  /// under a layer of min_m (reported) rather than leave the surfaces overlapping there: for a
  /// bone mesh that is not a true subchondral surface (a visualisation mesh, a coarse scan).
  bool cut_bone = false;
  /// Where the bone lies further from its partner over the arc than the thickest layer spans,
  /// build the bone up by at most this much under a layer of max_m (reported) rather than leave
  /// the vertex unshaped: for the same meshes, whose articular hollows are too deep (the Arm26
  /// trochlear notch: 12.5 mm in radius over a 10 mm trochlea). 0: no build-up.
  double fill_bone_m = 0.0;
};

/// The flexion axis the shaped cartilage turns about, and how congruent the surfaces are about
/// it: the mean over the shaped vertices near a partner of how much the partner's distance
/// varies over the arc, about the proximal frame's axis and about this one.
struct CartilageAxis {
  /// Where the axis comes from: the proximal frame's (no bone's cartilage shaped, or each turns
  /// about the frame's axis; nothing measured), fitted to the partner's surface, the proximal
  /// bone's articular_surface (its own axis), or the spec (ConformingCartilage::Axis::given).
  enum class Source { frame, fitted, articular_surface, spec };
  Source source = Source::frame;
  /// Whether the axis and its spreads were measured (any source but the frame).
  bool measured() const { return source != Source::frame; }
  FlexionAxis axis;
  double angle_from_frame_rad = 0.0, offset_from_centre_m = 0.0;  ///< from the frame's axis (the offset of this axis from the joint centre)
  double spread_frame_m = 0.0, spread_m = 0.0;
  int points = 0, evaluations = 0;
};

/// What shaping a bone's cartilage did (over the articular region of its contact mesh).
struct CartilageReport {
  bool conformed = false;
  int vertices = 0;             ///< in the articular region
  int conforming = 0;           ///< given a conforming thickness
  int at_min = 0, at_max = 0;   ///< of those, clamped to min_m / max_m
  double area_fraction = 0.0;   ///< of the region's area that conforms
  double thickness_min_m = 0.0, thickness_mean_m = 0.0, thickness_max_m = 0.0;  ///< over the conforming vertices (area-weighted mean)
  /// Largest min_m - required thickness: where the bones come closer over the arc than the
  /// thinnest layer allows (the two cartilage surfaces then overlap by this much there).
  double interference_m = 0.0;
  int cut = 0;              ///< vertices where the bone was cut back (cut_bone)
  double cut_max_m = 0.0;   ///< the deepest cut
  int filled = 0;           ///< vertices where the bone was built up (fill_bone_m)
  double fill_max_m = 0.0;  ///< the highest build-up
};

/// A fixed bone's articular surface as a smooth member of an implant family (mesh/implant)
/// fitted to it (`arthro implant fit`), installed on the bone as an implant is: the subchondral
/// surface the cartilage layer covers, where the bone's own mesh is too rough to articulate on
/// (a visualisation mesh, a coarse scan). Placed as the optimiser places that family.
struct ArticularSurface {
  std::string family;          ///< empty: the bone's own mesh
  std::vector<double> values;  ///< the family's parameters, in its order and units
  std::filesystem::path file;  ///< where they came from (reports, cache keys)
  double edge_m = 1.0e-3;      ///< the surface's mesh edge length
};

class BoneDerived;
class DistanceField;

struct BoneSpec {
  std::string name;
  std::filesystem::path mesh_file;       ///< a closed surface mesh, body frame
  /// When set, this mesh [m] (body frame) instead of `mesh_file`: a bone made in memory, such
  /// as an implanted bone the optimiser builds for each evaluation.
  std::shared_ptr<const TriMesh> mesh;
  /// When set, this contact mesh [m] (body frame) instead of decimating the bone's mesh: a
  /// caller that builds the same bone many times (the optimiser) decimates it once
  /// (bone_surfaces below) and hands the result in.
  std::shared_ptr<const TriMesh> contact_mesh;
  /// When set, with `mesh` and `contact_mesh` the surfaces it was made from: their signed
  /// distances and distance fields, built once and shared by every joint built from this bone
  /// (BoneDerived below).
  std::shared_ptr<const BoneDerived> derived;
  LengthUnit units = LengthUnit::mm;
  bool fixed = false;
  double density_kg_per_m3 = 1900.0;     ///< cortical/cancellous average
  double mass_kg = 0.0;                  ///< > 0: overrides the mesh mass (inertia scaled with it), e.g. to carry the hand
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  ///< initial pose
  int contact_faces = 3000;              ///< the mesh is decimated to about this many faces for contact (0: as read)
  double cartilage_m = 0.0015;           ///< articular cartilage: sphere radius (moving) or surface margin (fixed)
  /// The cartilage's elastic-foundation properties (equilibrium model): Young's modulus and
  /// Poisson ratio; its thickness is cartilage_m.
  double cartilage_modulus_Pa = 10e6;
  double cartilage_poisson_ratio = 0.45;
  double shell_spacing_m = 0.0;          ///< moving bones: least distance between shell spheres (0: every vertex)
  /// Moving bones: radius of the shell spheres (0: the cartilage thickness). A larger sphere is
  /// sunk into the bone along the vertex normal so its outside stays at the cartilage surface;
  /// fewer, larger spheres make a smoother surface at the same spacing (and a faster model).
  double shell_sphere_radius_m = 0.0;
  ContactRegion articular;               ///< moving bones: shell spheres only here (empty: the whole bone)
  /// Moving bones: a sparser shell outside the articular region (the shaft), so a bone that
  /// swings far (deep flexion) meets the other bones instead of passing through them.
  ContactRegion shaft;
  double shaft_spacing_m = 0.005;
  /// Moving bones: cartilage shaped to the partners (applied to the contact mesh when the
  /// spec does not hand one in; a handed-in contact_mesh is taken as already shaped).
  ConformingCartilage conforming;
  /// Fixed bones: the articular surface replaced by a family member (applied when the spec does
  /// not hand in `mesh`; a handed-in mesh is taken as the bone).
  ArticularSurface articular_surface;
  /// Whether the build installs `articular_surface` on this bone.
  bool installs_articular_surface() const { return fixed && !articular_surface.family.empty() && !mesh; }
  Material material{0.0, 0.0, 0.0, 0.0};
  double linear_damping = 0.0, angular_damping = 0.0;
  std::map<std::string, Eigen::Vector3d> landmarks_B;  ///< named points in the body frame [m]
};

/// An attachment put on the flexion axis (PointSpec::on_axis): which ("ligaments.NAME.origin")
/// and how far the axis' nearest point lies from the spec's point [m].
struct AxisAttachment {
  std::string where;
  double moved_m = 0.0;
};

/// A point on a bone (by name) in its body frame [m].
struct PointSpec {
  std::string bone;
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();
  /// The point of the joint's flexion axis nearest to p_B instead, at the spec's pose (an
  /// isometric ligament's origin): see place_on_axis.
  bool on_axis = false;
};

struct TissueSpec {
  std::string name;
  TissueKind kind = TissueKind::ligament;
  PointSpec origin, insertion;
  std::vector<PointSpec> via;                 ///< the initial path passes through these
  double stiffness_N_per_m = 0.0;             ///< whole tissue
  double slack_length_m = 0.0;                ///< > 0: as given; 0: from reference_strain
  double reference_strain = 0.0;              ///< strain at the initial pose when slack_length_m is 0
  double damping_Ns_per_m = 0.0;
  int segments = 1;                           ///< springs in the chain (segments - 1 nodes)
  double node_radius_m = 0.001;
  double node_mass_kg = 0.002;
  double node_damping = 0.0;
  /// The equilibrium model solves this chain's nodes, wrapping over bone (unset: as
  /// `equilibrium.wrap` says for every chain). The dynamic model's chains always wrap.
  std::optional<bool> wrap;
  double max_isometric_force_N = 0.0;         ///< muscles
  /// Blankevoort 1991 toe region: the strain up to which tension grows quadratically (0: a
  /// linear spring; published knee models use 0.06).
  double toe_strain = 0.0;
};

/// Soft-tissue bulk that bones meet before they meet each other (the flexor masses of arm and
/// forearm end flexion): a fixed cylinder from `from_m` to `to_m` (world frame [m]) of a radius.
struct BulkSpec {
  std::string name;
  Eigen::Vector3d from_m = Eigen::Vector3d::Zero(), to_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};

/// Which bones and landmarks the analysis measures: the proximal bone's and the distal bone's
/// anatomical frames (sim/analysis.h) and, optionally, a radius for pronation-supination.
struct JointRoles {
  analysis::Side side = analysis::Side::right;
  std::string proximal, distal, radius;        ///< bone names (radius may be empty)
  /// The joint's centre in the proximal bone's frame (a point of its flexion axis, e.g. the
  /// capitellum's centre); NaN: the proximal anatomical frame's origin.
  Eigen::Vector3d centre_P = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// The run stops with a ProcessError (the joint dislocated) when the centre carried by the
  /// distal bone is this far from where the proximal bone has it.
  double max_displacement_m = 0.015;
};

struct SettleSettings {
  double duration_s = 0.5;
};

/// The flexion servo: torque about the proximal frame's Z only, the other five DOF free.
struct ServoSettings {
  double stiffness_Nm_per_rad = 20.0;
  double damping_Nms_per_rad = 1.0;
  double max_torque_Nm = 4.0;
};

/// Holds the forearm's pronation-supination at its starting angle, as the examiner's hand does in
/// a passive test: an external torque about the forearm axis on the radius. 0 stiffness: free.
struct PronationHold {
  double stiffness_Nm_per_rad = 0.0;
  double damping_Nms_per_rad = 0.0;
  double max_torque_Nm = 2.0;
};

struct PassiveSettings {
  double max_flexion_rad = 2.618;      ///< target turning point (150 deg: beyond the bony limit, so ROM is measured)
  double min_flexion_rad = -0.1745;    ///< target at the end (-10 deg: into the extension stop)
  double speed_rad_per_s = 1.5708;     ///< 90 deg/s
  double hold_s = 0.3;                 ///< at each turning point
  ServoSettings servo;
  PronationHold pronation;
};

/// Muscles activated together on one schedule, a(t) after settling (added to the tone).
struct ActivationGroup {
  std::vector<std::string> muscles;
  TimeProfile activation;
};

struct ActiveSettings {
  std::vector<ActivationGroup> groups;  ///< flexors, and antagonists that brake them
  double duration_s = 4.0;
};

struct LaxitySettings {
  std::vector<double> loads_N{7.0, 15.0};
  std::string landmark = "ulnar_styloid";  ///< on the distal bone: where the force acts
  double ramp_s = 0.2;
};

struct OutputSettings {
  double rate_hz = 200.0;                  ///< recorded frames per simulated second
};

/// Which joint model puts the joint through its protocols.
enum class JointModel {
  dynamic,      ///< free bodies integrated in time by Bullet (the thesis' method)
  equilibrium,  ///< each frame a pose where the forces balance, found by Newton (sim/equilibrium.h)
};
/// "dynamic", "equilibrium"; InputError naming `key` and the choices otherwise.
JointModel parse_joint_model(const std::string& name, const std::string& key);
std::string joint_model_name(JointModel model);

/// The equilibrium model's settings (sim/equilibrium.h).
struct EquilibriumSettings {
  double flexion_step_rad = 0.0174533;   ///< passive sweeps: one solved pose every 1 deg
  double force_tolerance_N = 1e-6;       ///< converged when every free bone's residual force is below this
  double moment_tolerance_Nm = 1e-7;     ///< ... and its residual moment below this
  int max_iterations = 80;               ///< Newton iterations per pose before the run fails
  double field_spacing_m = 0.5e-3;       ///< grid of the bones' signed-distance fields
  ContactLawKind contact_law = ContactLawKind::linear;
  /// Tissues of more than one segment wrap over bone: their chain's nodes are unknowns of the
  /// energy (the dynamic model's chain solved quasi-statically). Off: straight segments
  /// through the via points, fixed on their bones.
  bool wrap = false;
  /// Wrapping chains: a zero-rest-length spring of this stiffness on every segment, so a chain
  /// without tension (a slack ligament, a muscle at rest) still has one shape; it adds
  /// k x segment length to each segment's tension.
  double wrap_regularisation_N_per_m = 0.1;
  /// Wrapping chains: 1/2 k (l - L / N)^2 per segment keeps the nodes evenly spaced along the
  /// chain (zero, and no force, when they are; nodes cannot bunch where the chain bends).
  double wrap_spacing_N_per_m = 100.0;
  /// Wrapping nodes against bone: force k d^2 / r at a depth d below the node's radius r.
  double node_contact_stiffness_N_per_m = 1e6;
};

/// How the dynamic model's bones meet each other and the bulk.
enum class DynamicContact {
  shell,               ///< Bullet's rigid (or spring-damper) contact of the moving bones' sphere shells
  elastic_foundation,  ///< the equilibrium model's law (sim/articular_contact.h) as a force, Bullet only integrating
};

/// The dynamic model's tissue chains (sim::Tissue's two laws).
enum class DynamicChains {
  segments,      ///< each segment a spring of its share of the slack length (the thesis')
  whole_length,  ///< the equilibrium model's wrapping chain: the whole length's force, nodes kept evenly spaced
};

/// The dynamic model's contact and chains (its engine settings are JointSpec::solver).
struct DynamicSettings {
  DynamicContact contact = DynamicContact::shell;
  /// whole_length takes its spacing and regularisation springs from EquilibriumSettings'
  /// wrap_spacing_N_per_m and wrap_regularisation_N_per_m.
  DynamicChains chains = DynamicChains::segments;
  /// elastic_foundation: the layer's relaxation time tau of the Kelvin-Voigt damping
  /// (pressure p(d) + tau dp/dd dd/dt), which takes the energy out of the bones' bounce.
  double contact_damping_s = 1e-3;
  /// Bullet's time step, iterations and contact settings (the joint spec's `solver` keys).
  SolverSettings solver;
};

/// The joint itself, whichever model moves it: its bones (surfaces, cartilage, landmarks), its
/// ligaments and muscles, the soft-tissue bulk, and which bone plays which role.
struct Anatomy {
  std::vector<BoneSpec> bones;
  std::vector<TissueSpec> tissues;
  std::vector<BulkSpec> bulk;
  JointRoles roles;
};

/// A joint spec: the anatomy both models share, each model's own settings, and the protocols'.
struct JointSpec {
  std::string name;
  Anatomy anatomy;
  JointModel model = JointModel::dynamic;
  EquilibriumSettings equilibrium;
  DynamicSettings dynamic;
  /// Activation of every muscle throughout every protocol (muscle tone): the co-contraction
  /// that keeps a living joint's surfaces pressed together. The active protocol adds to it.
  double muscle_tone = 0.0;
  Eigen::Vector3d gravity_W{0.0, -9.81, 0.0};
  SettleSettings settle;
  PassiveSettings passive;
  ActiveSettings active;
  LaxitySettings laxity;
  OutputSettings output;
};

/// The built joint: the model and what the analysis needs to measure it.
struct Joint {
  JointSpec spec;
  Model model;
  int proximal = -1, distal = -1, radius = -1;   ///< body indices
  Eigen::Isometry3d X_PA = Eigen::Isometry3d::Identity();  ///< proximal anatomical frame in its body frame
  Eigen::Isometry3d X_DF = Eigen::Isometry3d::Identity();  ///< forearm frame in the distal body frame
  Eigen::Vector3d p_D_track = Eigen::Vector3d::Zero();     ///< tracked point (four-point COR): the ulnar styloid
  Eigen::Vector3d p_R_radial_styloid = Eigen::Vector3d::Zero();  ///< radius body frame
  Eigen::Vector3d p_D_radial_styloid = Eigen::Vector3d::Zero();  ///< the same point carried by the ulna at the initial pose
  Eigen::Vector3d p_P_centre = Eigen::Vector3d::Zero();  ///< joint centre in the proximal bone (roles.centre_P or the frame origin)
  Eigen::Vector3d p_D_centre = Eigen::Vector3d::Zero();  ///< ... carried by the distal bone from the initial pose
  std::vector<int> contact_faces;              ///< per bone, after decimation
  /// Per bone (bulk: null): its closed surface as read, in canonical vertex and face order, and
  /// the contact mesh decimated from it [m], body frame. The equilibrium model's distance
  /// fields come from the surface, its contact samples from the contact mesh.
  std::vector<std::shared_ptr<const TriMesh>> surface_B, contact_B;
  /// Per bone: signed distance to its contact mesh (body frame), where the spec handed it in
  /// (BoneSpec::derived) or the interpenetration check needed it (null elsewhere); the
  /// equilibrium model reuses it.
  std::vector<std::shared_ptr<const mesh::SignedDistance>> contact_distance_B;
  std::vector<int> shell_spheres;              ///< per bone (0 for fixed)
  /// Per bone: its shell against its cartilage surface over the articular region (empty, 0
  /// points, for fixed bones and the bulk; sim::shell_fidelity).
  std::vector<ShellFidelity> shell_fidelity;
  /// Per bone (bulk included): what shaping its cartilage did (conformed = false: not shaped).
  std::vector<CartilageReport> cartilage;
  /// The axis the shaped cartilage turned about; source frame: the proximal frame's Z through the
  /// joint centre, nothing measured (no cartilage shaped, or shaped about that axis).
  CartilageAxis cartilage_axis;
  /// The attachments the spec put on the flexion axis (PointSpec::on_axis), in the spec's order;
  /// `spec` holds them where they went, unmarked.
  std::vector<AxisAttachment> axis_attachments;
  /// Least cartilage-to-cartilage gap at the initial pose; negative: the cartilage starts
  /// compressed (allowed; bone surfaces that cross are a ProcessError).
  double initial_gap_m = 0.0;
};

/// A bone's surfaces as a model uses them: the whole surface (canonical order for the
/// equilibrium model) and the contact mesh (decimated to contact_faces with the articular
/// region kept denser, or the whole surface for the equilibrium model's fixed bones, or the
/// spec's contact_mesh when given). InputError for a mesh that cannot be read.
struct BoneSurfaces {
  std::shared_ptr<const TriMesh> surface, contact;
};
BoneSurfaces bone_surfaces(const BoneSpec& bone, JointModel model);
/// Whose reading of the bones (bone_surfaces) a spec's joint takes: the equilibrium model's for
/// the equilibrium model and for the dynamic model on the elastic foundation, so that the two
/// press the same contact samples on the same fields; the dynamic model's own otherwise.
JointModel surfaces_model(const JointSpec& spec);

/// What a bone's surfaces give a model, for a caller that builds the same bone many times (the
/// optimiser, for the bones an implant does not change): the surfaces as bone_surfaces made
/// them for `model`, the signed distances to both, and the surface's distance fields, each made
/// on first request (a field at the spacing and band a contact asks for) and then kept. Handed
/// in as BoneSpec::derived with mesh = surface and contact_mesh = contact; a build for another
/// model, or with other meshes, ignores it. Thread-safe.
class BoneDerived {
 public:
  BoneDerived(BoneSurfaces surfaces, JointModel model);
  ~BoneDerived();
  const BoneSurfaces& surfaces() const { return surfaces_; }
  /// Whether it stands for `bone`'s surfaces when a `model` joint is built.
  bool describes(const BoneSpec& bone, JointModel model) const;
  std::shared_ptr<const mesh::SignedDistance> surface_distance() const;
  /// The surface's when the contact mesh is the surface.
  std::shared_ptr<const mesh::SignedDistance> contact_distance() const;
  std::shared_ptr<const DistanceField> field(double spacing_m, double band_m) const;

 private:
  BoneSurfaces surfaces_;
  JointModel model_;
  struct Cache;
  std::unique_ptr<Cache> cache_;
};

/// The frame in which an implant family (and an ArticularSurface) sits on the proximal bone:
/// origin at the joint centre (roles.centre_P), x lateral (from the medial to the lateral
/// epicondyle), y towards the humeral head, z anterior; mirrored for a right limb. InputError
/// naming the missing landmark or the joint centre.
mesh::implant::Placement proximal_placement(const JointSpec& spec);

/// The bone pairs of the articular contact (sim/articular_contact.h), by spec index: each moving
/// bone, the distal bone first and then the others in spec order, with the bones its samples
/// press on: every fixed bone and every moving bone earlier in the spec (each pair of moving
/// bones once). Cartilage shaping measures a bone against the same partners.
struct ContactBone {
  std::size_t bone;
  std::vector<std::size_t> against;
};
std::vector<ContactBone> contact_bones(const JointSpec& spec, int distal);

/// Every bone's surfaces (bone_surfaces), the moving bones' contact meshes then shaped by their
/// conforming cartilage (sim/cartilage.h) against the others; `reports` (when given) gets one
/// entry per bone. A caller that builds the joint many times with one bone replaced (the
/// optimiser) shapes the others once, against the native bones, and hands them in.
std::vector<BoneSurfaces> joint_surfaces(const JointSpec& spec, std::vector<CartilageReport>* reports = nullptr, CartilageAxis* axis = nullptr);

/// Moves each tissue attachment the spec marks on_axis to the point of `axis_W` nearest to it (at
/// the spec's pose; the joint's axis is the CartilageAxis joint_surfaces reports) and clears the
/// mark, so that a spec derived from this one (an implanted joint, whose articular axis is the
/// implant's) keeps the points on the bone. InputError naming the attachment for an unknown bone.
/// Returns what it moved.
std::vector<AxisAttachment> place_on_axis(JointSpec& spec, const FlexionAxis& axis_W);

/// Reads the meshes and builds the model. Throws InputError naming the bone, tissue or landmark
/// (missing mesh, unknown bone, missing landmark, bad value) and ProcessError when the bone
/// surfaces (not their cartilage) start interpenetrating.
Joint build_joint(const JointSpec& spec, Progress& progress);

/// The direction (world frame, per unit of moment) of the moment that does work on the flexion
/// angle alone, not on the valgus or the internal rotation of the joint angles (flexion about the
/// proximal Z, valgus about the floating axis, internal rotation about the forearm's Y;
/// sim/analysis): the dual of Z in that basis, Z less its part along the forearm axis over
/// 1 - (Z.Y)^2 (Z itself for a forearm along Z). A torque about Z itself would also turn a
/// forearm in valgus about its own axis, by its projection Z.Y. The bodies' relative angular
/// velocity along it is the flexion angle's rate.
Eigen::Vector3d flexion_axis(const Joint& joint, const std::vector<BodyState>& s);

/// How far the joint centre carried by the distal bone (at X_WD) lies from where the proximal bone
/// (at X_WP) has it [m]: what `joint.max_displacement_mm` guards (both models) and what
/// `simulate --json` reports per run.
double centre_displacement_m(const Joint& joint, const Eigen::Isometry3d& X_WP, const Eigen::Isometry3d& X_WD);

/// The flexion angle [rad] and its rate for body states `s`.
struct FlexionReading {
  double angle = 0.0, rate = 0.0;
};
FlexionReading flexion_of(const Joint& joint, const std::vector<BodyState>& s);

/// Pronation [rad] (positive) of the radius about the forearm axis, from where the distal bone
/// carried the radial styloid at the start (analysis::pronation_angle), and what holding it
/// needs: the styloid's position, the angle's gradient there (world frame [rad/m], zero on the
/// forearm axis) and its rate, from the styloid's velocity on the radius against that of the
/// same point carried by the distal bone. Zero without a radius.
struct PronationReading {
  double angle = 0.0, rate = 0.0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero(), gradient_W = Eigen::Vector3d::Zero();
};
PronationReading pronation_of(const Joint& joint, const std::vector<BodyState>& s);

}  // namespace arthro::sim
