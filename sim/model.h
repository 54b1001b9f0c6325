#pragma once
// The physics model: bodies, their shapes and materials, soft tissues, external loads, gravity
// and solver settings. Built once, then never changed while the engine steps it (sim::World).
// All quantities are SI; frame letters follow DESIGN.md: X_WB is the pose of body frame B in
// the world W, p_B a point in B.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/tri_mesh.h"
#include "sim/distance_field.h"
#include "sim/state.h"

namespace arthro::sim {

/// Contact material of a body. Bullet combines two bodies' values by multiplying them, so a
/// static ground with restitution 1 and friction 1 leaves the moving body's values in charge.
struct Material {
  double restitution = 0.0;               ///< [0, 1]
  double friction = 0.0;                  ///< Coulomb coefficient, >= 0
  /// 0: rigid contact; > 0: a spring-damper contact (needs SolverSettings::split_impulse off).
  double contact_stiffness_N_per_m = 0.0;
  double contact_damping_Ns_per_m = 0.0;  ///< used with contact_stiffness_N_per_m
};

enum class ShapeKind {
  sphere,               ///< radius_m, centred on the body origin
  box,                  ///< half_extents_m, centred on the body origin
  cylinder,             ///< radius_m, half-height half_extents_m.z(), axis along body z
  plane,                ///< normal . p_B = offset_m (fixed bodies only)
  mesh,                 ///< concave triangle mesh (fixed bodies only)
  sphere_shell,         ///< spheres of radius_m centred at centres_B (moving concave bodies)
  convex_decomposition, ///< HACD convex hulls of `mesh` (moving concave bodies)
};

struct Shape {
  ShapeKind kind = ShapeKind::sphere;
  double radius_m = 0.0;
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0.0;
  TriMesh mesh;                 ///< body frame [m]
  Eigen::MatrixX3d centres_B;   ///< sphere_shell centres, body frame [m]
  int clusters = 8;             ///< convex_decomposition: fewest hulls HACD may stop at
  double concavity_m = 0.002;   ///< convex_decomposition: largest concavity a hull may hide
  /// Collision margin [m]. Boxes, cylinders and hulls keep their outer size (Bullet shrinks the
  /// core by the margin); a mesh's triangles are thickened by it. Spheres ignore it.
  double margin_m = 1e-4;
};

struct Body {
  std::string name;
  Shape shape;
  Material material;
  bool fixed = false;                              ///< never moves (mass ignored)
  double mass_kg = 0.0;
  Eigen::Vector3d p_B_com = Eigen::Vector3d::Zero(); ///< centre of mass in the body frame
  Eigen::Matrix3d I_com_B = Eigen::Matrix3d::Zero(); ///< inertia about the COM, body axes [kg m^2]
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity(); ///< initial pose
  Eigen::Vector3d v_W_com = Eigen::Vector3d::Zero();      ///< initial COM velocity [m/s]
  Eigen::Vector3d w_W = Eigen::Vector3d::Zero();          ///< initial angular velocity [rad/s]
  /// Tissue nodes collide with this body (false for soft-tissue bulk the tissues run through).
  bool touches_tissue = true;
  /// Where tissue nodes meet this body, when set: a node's radius above this field's zero level
  /// (body frame), instead of at the body's shape (sim/internal/node_field_contact.h).
  std::shared_ptr<const DistanceField> node_surface;
  double linear_damping = 0.0;  ///< fraction of velocity lost per second, [0, 1)
  double angular_damping = 0.0; ///< fraction of angular velocity lost per second, [0, 1)
};

/// A point fixed on a body, or in the world when body < 0.
struct Attachment {
  int body = -1;
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();
};

enum class TissueKind { ligament, muscle };

/// A piecewise-linear function of time: (t [s], value) pairs in increasing t, held constant
/// before the first and after the last. Empty means constantly `empty_value`.
struct TimeProfile {
  std::vector<std::pair<double, double>> points;
  double at(double t_s, double empty_value) const;
};

/// Segmented soft tissue ("wrapping by segmentation"): `nodes` spheres in a chain from origin to
/// insertion, joined by nodes + 1 damped, tension-only springs in series. The spheres collide
/// with bodies (never with each other) and slide over them, so the chain finds the shortest
/// path over bone. With nodes = 0 the tissue is one straight spring.
///
/// Tension of segment i, of length l_i (rest length slack/(n+1), stiffness k(n+1), damping
/// c(n+1)): max(0, k(n+1)(l_i - slack/(n+1)) + c(n+1) dl_i/dt) + a(t) F_max. With
/// `whole_length`, the equilibrium model's wrapping chain (sim/equilibrium.h) instead: of the
/// chain's length L = sum l_i, max(0, k(L - slack) + c dL/dt) + a(t) F_max + k_r l_i +
/// k_s (l_i - L/(n+1)) + c(n+1)(dl_i/dt - (dL/dt)/(n+1)), the same in every segment but for the
/// last three terms (a weak spring per segment, k_r; one that keeps the nodes evenly spaced, k_s;
/// and the segments' own damping of the nodes' motion along the chain, zero at rest). A node's
/// weight can then not slide it down a slack chain until the segments above it pull
/// elastically, and at rest the chain pulls as the equilibrium model's does. Either law's
/// elastic part follows Blankevoort's curve when toe_strain > 0.
struct Tissue {
  std::string name;
  TissueKind kind = TissueKind::ligament;
  Attachment origin, insertion;
  /// Via points on their bodies (body -1: a world point). A tissue of one segment (no nodes)
  /// passes through them in both models, as over frictionless pulleys fixed on those bodies, its
  /// law on the whole path's length; a chain's nodes only start on that path.
  std::vector<Attachment> via;
  int nodes = 0;
  double node_radius_m = 1e-3;
  double node_mass_kg = 1e-3;
  double node_friction = 0.0;
  double node_damping = 0.0;            ///< fraction of node velocity lost per second
  double stiffness_N_per_m = 0.0;       ///< of the whole tissue
  double slack_length_m = 0.0;          ///< whole tissue; no tension when shorter
  double damping_Ns_per_m = 0.0;        ///< of the whole tissue
  double max_isometric_force_N = 0.0;   ///< muscles
  /// Blankevoort 1991 toe strain of the force-strain curve (0: linear, as the equation above).
  double toe_strain = 0.0;
  bool whole_length = false;                ///< the equilibrium model's chain law (above)
  double chain_spacing_N_per_m = 0.0;       ///< k_s of that law
  double chain_regularisation_N_per_m = 0.0;///< k_r of that law
  TimeProfile activation;               ///< muscles: a(t) in [0, 1]; empty: 0
  /// The run stops with a ProcessError when length / slack length exceeds this (0: no limit).
  double overstretch_limit = 3.0;
};

enum class LoadFrame { world, body };

/// A force and torque on a body, applied at p_B, expressed in the world or the body frame, and
/// scaled over time by `profile` (empty: constant 1).
struct Load {
  int body = 0;
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();
  LoadFrame frame = LoadFrame::world;
  TimeProfile profile;
};

struct SolverSettings {
  double time_step_s = 1e-3;
  int iterations = 50;
  /// Split impulse for every penetration (threshold 0): positional correction does not add
  /// velocity, which is what keeps elastic bounces from gaining energy.
  bool split_impulse = true;
  double split_impulse_penetration_threshold_m = 0.0;
  double erp = 0.2;
  /// Below this approach speed a contact does not bounce [m/s].
  double restitution_velocity_threshold_m_per_s = 0.05;
  /// Bullet length units per metre. Results agree within 2e-4 from 10 to 1000 (tested); at 1
  /// and below, Bullet's absolute GJK tolerances let 1 mm spheres sink into convex shapes
  /// (0.02 mm at 1, 0.85 mm at 0.1). 100: bones are tens of units, tissue spheres 0.1.
  double length_scale = 100.0;
  /// A moving body's sphere shell meets a fixed mesh at the spheres within reach of it only,
  /// with the points Bullet's sphere-triangle detector makes (sim/internal/shell_collision.h):
  /// the same contacts as Bullet's compound walk over every sphere, solved in another order.
  /// false: that walk (the tests compare the two).
  bool cull_shell_spheres = true;
  /// The run stops with a ProcessError when the total kinetic energy exceeds this [J].
  double max_kinetic_energy_J = 1e4;
};

struct Model;

/// A force on a body's centre of mass and a torque about it, world frame.
struct BodyWrench {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();
};

/// Forces the engine does not compute itself (the elastic-foundation contact of
/// sim/articular_contact.h): evaluated from each state, applied by the next step, as the
/// tissues' forces are. An implementation may keep caches (hence not const); each engine steps
/// its own clone, so one model can be simulated on several threads.
class ForceField {
 public:
  virtual ~ForceField() = default;
  /// Adds the forces at `state` to `wrenches` (one per body of `model`) and the contact points
  /// they make to `contacts`.
  virtual void add(const Model& model, const State& state, std::vector<BodyWrench>& wrenches, std::vector<ContactPoint>& contacts) = 0;
  virtual std::unique_ptr<ForceField> clone() const = 0;
};

struct Model {
  std::vector<Body> bodies;
  std::vector<Tissue> tissues;
  std::vector<Load> loads;
  std::vector<std::shared_ptr<const ForceField>> force_fields;
  /// Pairs of bodies the engine does not collide (a force field makes their contact).
  std::vector<std::pair<int, int>> no_collision;
  Eigen::Vector3d gravity_W{0.0, 0.0, -9.81};
  SolverSettings solver;
};

/// Throws InputError naming the first non-physical value ("bodies[1] 'ulna': mass_kg = -2").
void check_model(const Model& model);

/// A tissue's path at the bodies' initial poses [m, world]: origin, via points, insertion (an
/// attachment with body -1 is in the world frame).
std::vector<Eigen::Vector3d> initial_path(const Model& model, const Tissue& tissue);

/// A chain's starting node centres [m, world]: `tissue.nodes` points evenly spaced along
/// `initial_path` (both joint models).
std::vector<Eigen::Vector3d> initial_chain(const Model& model, const Tissue& tissue);

/// A moving body from a closed mesh (body frame = mesh frame) of the given density [kg/m^3]:
/// mass, centre of mass and inertia from the mesh; `shape` is how it collides.
Body body_from_mesh(std::string name, const TriMesh& mesh_B, double density_kg_per_m3, Shape shape);

/// Sphere shell of a mesh: spheres of `radius_m` on the vertices of mesh_B (body frame),
/// spaced at least `spacing_m` apart (0: every vertex).
Shape sphere_shell(const TriMesh& mesh_B, double radius_m, double spacing_m);

/// How well a sphere shell stands for a layer of `thickness_m` over a surface: at each surface
/// point p (outward unit normal n) the height, along n, of the outermost sphere surface above p,
/// against the thickness. A point no sphere lies over (its normal line misses them all) is
/// uncovered. Measured where a shell should hold the cartilage surface.
struct ShellFidelity {
  int points = 0;
  double mean_abs_m = 0.0, p99_abs_m = 0.0, max_abs_m = 0.0;  ///< |height - thickness| at covered points
  double deepest_valley_m = 0.0;   ///< largest thickness - height (between spheres)
  double highest_bump_m = 0.0;     ///< largest height - thickness (over spheres, convex spots)
  double uncovered_fraction = 0.0; ///< of the points
};
ShellFidelity shell_fidelity(const Eigen::MatrixX3d& points, const Eigen::MatrixX3d& normals, const Eigen::MatrixX3d& centres, double radius_m, double thickness_m);

}  // namespace arthro::sim
