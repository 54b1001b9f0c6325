#include "sim/joint.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "common/error.h"
#include "mesh/decimate.h"
#include "mesh/implant/family.h"
#include "mesh/mesh_io.h"
#include "mesh/metrics.h"
#include "mesh/normals.h"
#include "mesh/signed_distance.h"
#include "mesh/topology.h"
#include "sim/articular_contact.h"
#include "sim/cartilage.h"
#include "sim/distance_field.h"

namespace arthro::sim {

JointModel parse_joint_model(const std::string& name, const std::string& key) {
  if (name == "dynamic") return JointModel::dynamic;
  if (name == "equilibrium") return JointModel::equilibrium;
  throw InputError(key + ": unknown joint model '" + name + "' (expected equilibrium or dynamic)");
}

std::string joint_model_name(JointModel model) { return model == JointModel::dynamic ? "dynamic" : "equilibrium"; }

bool ContactRegion::contains(const Eigen::Vector3d& p) const {
  if (spheres.empty()) return true;
  for (const auto& [c, r] : spheres)
    if ((p - c).squaredNorm() <= r * r) return true;
  return false;
}

namespace {

int bone_index(const JointSpec& spec, const std::string& name, const std::string& where) {
  for (std::size_t i = 0; i < spec.anatomy.bones.size(); ++i)
    if (spec.anatomy.bones[i].name == name) return static_cast<int>(i);
  std::string list;
  for (const auto& b : spec.anatomy.bones) list += (list.empty() ? "" : ", ") + b.name;
  throw InputError(where + ": no bone named '" + name + "' (bones: " + list + ")");
}

const Eigen::Vector3d& landmark(const BoneSpec& bone, const std::string& name, const std::string& role) {
  const auto it = bone.landmarks_B.find(name);
  if (it == bone.landmarks_B.end())
    throw InputError("bones." + bone.name + ".landmarks_mm: missing '" + name + "' (needed for the " + role + " frame)");
  return it->second;
}

}  // namespace

BoneSurfaces bone_surfaces(const BoneSpec& bs, JointModel model) {
  if (bs.derived && bs.derived->describes(bs, model)) return bs.derived->surfaces();
  BoneSurfaces out;
  // The equilibrium model reads the bones in canonical order, so its poses do not depend on
  // how a file numbers its vertices and faces (the dynamic model keeps the file's order: its
  // contact order, and so its motion, follows it).
  TriMesh full = bs.mesh ? *bs.mesh : mesh::read_mesh(bs.mesh_file, bs.units);
  if (model == JointModel::equilibrium) full = mesh::canonical_order(full);
  out.surface = std::make_shared<const TriMesh>(std::move(full));
  if (bs.contact_mesh) {
    out.contact = bs.contact_mesh;
    return out;
  }
  out.contact = out.surface;
  // The equilibrium model's fixed bones keep their whole mesh: it is what their distance
  // fields sample, and no decimation runs again for each implant an optimiser tries.
  const bool keep_whole = model == JointModel::equilibrium && bs.fixed;
  if (bs.contact_faces > 0 && out.surface->num_faces() > bs.contact_faces && !keep_whole) {
    mesh::DecimateConfig dc;
    dc.cost = mesh::DecimateCost::garland_heckbert;
    dc.target_faces = bs.contact_faces;
    if (!bs.articular.spheres.empty())
      for (const auto& [c, r] : bs.articular.spheres) dc.roi.spheres.push_back({c, r});
    Progress quiet;
    out.contact = std::make_shared<const TriMesh>(mesh::decimate(*out.surface, dc, quiet).mesh);
  }
  return out;
}

JointModel surfaces_model(const JointSpec& spec) {
  return spec.model == JointModel::dynamic && spec.dynamic.contact == DynamicContact::elastic_foundation ? JointModel::equilibrium : spec.model;
}

struct BoneDerived::Cache {
  std::mutex mutex;
  std::shared_ptr<const mesh::SignedDistance> surface, contact;
  struct Field {
    double spacing_m, band_m;
    std::shared_ptr<const DistanceField> field;
  };
  std::vector<Field> fields;
};

BoneDerived::BoneDerived(BoneSurfaces surfaces, JointModel model) : surfaces_(std::move(surfaces)), model_(model), cache_(std::make_unique<Cache>()) {
  if (!surfaces_.surface || !surfaces_.contact) throw std::logic_error("BoneDerived: a bone's surface and contact mesh are both needed");
}

BoneDerived::~BoneDerived() = default;

bool BoneDerived::describes(const BoneSpec& bone, JointModel model) const {
  return model == model_ && bone.mesh == surfaces_.surface && bone.contact_mesh == surfaces_.contact;
}

std::shared_ptr<const mesh::SignedDistance> BoneDerived::surface_distance() const {
  std::lock_guard<std::mutex> lock(cache_->mutex);
  if (!cache_->surface) cache_->surface = std::make_shared<const mesh::SignedDistance>(*surfaces_.surface);
  return cache_->surface;
}

std::shared_ptr<const mesh::SignedDistance> BoneDerived::contact_distance() const {
  if (surfaces_.contact == surfaces_.surface) return surface_distance();
  std::lock_guard<std::mutex> lock(cache_->mutex);
  if (!cache_->contact) cache_->contact = std::make_shared<const mesh::SignedDistance>(*surfaces_.contact);
  return cache_->contact;
}

std::shared_ptr<const DistanceField> BoneDerived::field(double spacing_m, double band_m) const {
  const std::shared_ptr<const mesh::SignedDistance> distance = surface_distance();
  std::lock_guard<std::mutex> lock(cache_->mutex);
  for (const Cache::Field& f : cache_->fields)
    if (f.spacing_m == spacing_m && f.band_m == band_m) return f.field;
  cache_->fields.push_back({spacing_m, band_m, std::make_shared<const DistanceField>(distance, spacing_m, band_m)});
  return cache_->fields.back().field;
}

namespace {

// Building a joint, step by step: each bone's rigid body (its contact shell when it moves), the
// soft-tissue bulk, the anatomical frames, the tissues, and the check that the bones do not
// start inside each other.

// A bone's body from its surfaces: for a moving bone, shell spheres on the contact mesh's
// articular (and shaft) vertices sunk so their outside is the cartilage, and the shell's
// fidelity to that cartilage surface.
Body bone_body(const BoneSpec& bs, const BoneSurfaces& surfaces, ShellFidelity& fidelity) {
  const TriMesh& full = *surfaces.surface;
  const TriMesh& contact = *surfaces.contact;
  Shape shape;
  if (bs.fixed) {
    shape.kind = ShapeKind::mesh;
    shape.mesh = contact;
    shape.margin_m = bs.cartilage_m;
  } else {
    if (!(bs.cartilage_m > 0)) throw InputError("bones." + bs.name + ".cartilage_mm: a moving bone needs cartilage > 0 (its shell spheres' outside), got " + std::to_string(bs.cartilage_m * 1e3));
    const double radius = bs.shell_sphere_radius_m > 0 ? bs.shell_sphere_radius_m : bs.cartilage_m;
    if (radius < bs.cartilage_m) throw InputError("bones." + bs.name + ".shell_sphere_radius_mm: must be at least cartilage_mm");
    // Shell spheres on the articular region's vertices, sunk so their outside is the cartilage.
    const Eigen::MatrixX3d normals = mesh::vertex_normals(contact);
    auto shell_of = [&](auto inside, double spacing) {
      TriMesh region;
      std::vector<Eigen::Vector3d> centres;
      for (Eigen::Index v = 0; v < contact.num_vertices(); ++v)
        if (inside(Eigen::Vector3d(contact.V.row(v).transpose())))
          centres.push_back(Eigen::Vector3d(contact.V.row(v).transpose()) - (radius - bs.cartilage_m) * Eigen::Vector3d(normals.row(v).transpose()));
      region.V.resize(static_cast<Eigen::Index>(centres.size()), 3);
      for (std::size_t k = 0; k < centres.size(); ++k) region.V.row(static_cast<Eigen::Index>(k)) = centres[k].transpose();
      region.F.resize(0, 3);
      return sphere_shell(region, radius, spacing).centres_B;
    };
    const Eigen::MatrixX3d joint_part = shell_of([&](const Eigen::Vector3d& p) { return bs.articular.contains(p); }, bs.shell_spacing_m);
    if (joint_part.rows() == 0) throw InputError("bones." + bs.name + ".articular_mm: no vertex of the contact mesh is inside the region");
    Eigen::MatrixX3d shaft_part(0, 3);
    if (!bs.shaft.spheres.empty())
      shaft_part = shell_of([&](const Eigen::Vector3d& p) { return bs.shaft.contains(p) && !bs.articular.contains(p); }, bs.shaft_spacing_m);
    shape.kind = ShapeKind::sphere_shell;
    shape.radius_m = radius;
    shape.centres_B.resize(joint_part.rows() + shaft_part.rows(), 3);
    shape.centres_B << joint_part, shaft_part;
    // The shell against the cartilage surface it stands for, over the articular region: at
    // its vertices and face centres.
    std::vector<Eigen::Vector3d> at, normal;
    for (Eigen::Index v = 0; v < contact.num_vertices(); ++v)
      if (const Eigen::Vector3d p = contact.V.row(v).transpose(); bs.articular.contains(p)) at.push_back(p), normal.push_back(normals.row(v).transpose());
    for (Eigen::Index f = 0; f < contact.num_faces(); ++f) {
      const Eigen::Vector3d a = contact.V.row(contact.F(f, 0)), b = contact.V.row(contact.F(f, 1)), c = contact.V.row(contact.F(f, 2));
      const Eigen::Vector3d n = (b - a).cross(c - a);
      if (!bs.articular.contains(a) || !bs.articular.contains(b) || !bs.articular.contains(c) || !(n.norm() > 0)) continue;
      at.push_back((a + b + c) / 3.0), normal.push_back(n.normalized());
    }
    Eigen::MatrixX3d P(static_cast<Eigen::Index>(at.size()), 3), N(static_cast<Eigen::Index>(at.size()), 3);
    for (std::size_t k = 0; k < at.size(); ++k) P.row(static_cast<Eigen::Index>(k)) = at[k].transpose(), N.row(static_cast<Eigen::Index>(k)) = normal[k].transpose();
    fidelity = shell_fidelity(P, N, shape.centres_B, radius, bs.cartilage_m);
  }
  Body body;
  if (bs.fixed) {
    body.name = bs.name;
    body.shape = std::move(shape);
    body.fixed = true;
  } else {
    if (!(bs.density_kg_per_m3 > 0) || !std::isfinite(bs.density_kg_per_m3))
      throw InputError("bones." + bs.name + ".density_kg_per_m3: must be positive, got " + std::to_string(bs.density_kg_per_m3));
    try {
      body = body_from_mesh(bs.name, full, bs.density_kg_per_m3, std::move(shape));
    } catch (const InputError& e) {
      // Name the file the bone came from: the fix is there (arthro repair).
      throw InputError(bs.mesh ? std::string(e.what()) : bs.mesh_file.string() + ": bones." + bs.name + ": " + e.what());
    }
    if (bs.mass_kg > 0) {
      body.I_com_B *= bs.mass_kg / body.mass_kg;
      body.mass_kg = bs.mass_kg;
    } else if (bs.mass_kg < 0 || !std::isfinite(bs.mass_kg)) {
      throw InputError("bones." + bs.name + ".mass_kg: must be >= 0 (0: from the mesh), got " + std::to_string(bs.mass_kg));
    }
  }
  body.material = bs.material;
  body.X_WB = bs.X_WB;
  body.linear_damping = bs.linear_damping;
  body.angular_damping = bs.angular_damping;
  return body;
}

// A fixed cylinder of soft-tissue bulk (axis along the body's z).
Body bulk_body(const BulkSpec& bulk, const Model& model) {
  const Eigen::Vector3d axis = bulk.to_m - bulk.from_m;
  if (!(axis.norm() > 0) || !(bulk.radius_m > 0) || !axis.allFinite())
    throw InputError("bulk." + bulk.name + ": needs distinct from_mm and to_mm and a positive radius_mm");
  for (const Body& b : model.bodies)
    if (b.name == bulk.name) throw InputError("bulk." + bulk.name + ": the name is used by a bone");
  Body b;
  b.name = bulk.name;
  b.fixed = true;
  b.touches_tissue = false;  // the muscles run through their own bulk
  b.shape.kind = ShapeKind::cylinder;
  b.shape.radius_m = bulk.radius_m;
  b.shape.half_extents_m = Eigen::Vector3d(0, 0, 0.5 * axis.norm());
  b.X_WB.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis.normalized()).toRotationMatrix();
  b.X_WB.translation() = 0.5 * (bulk.from_m + bulk.to_m);
  return b;
}

// The roles' bone indices, the anatomical frames and the points the analysis tracks.
void set_frames(Joint& joint) {
  const JointSpec& spec = joint.spec;
  const JointRoles& roles = spec.anatomy.roles;
  joint.proximal = bone_index(spec, roles.proximal, "joint.proximal");
  joint.distal = bone_index(spec, roles.distal, "joint.distal");
  if (!roles.radius.empty()) joint.radius = bone_index(spec, roles.radius, "joint.radius");
  if (joint.proximal == joint.distal) throw InputError("joint: proximal and distal are the same bone '" + roles.proximal + "'");
  const BoneSpec& prox = spec.anatomy.bones[static_cast<std::size_t>(joint.proximal)];
  const BoneSpec& dist = spec.anatomy.bones[static_cast<std::size_t>(joint.distal)];
  joint.X_PA = analysis::humerus_frame(landmark(prox, "medial_epicondyle", "proximal"), landmark(prox, "lateral_epicondyle", "proximal"),
                                       landmark(prox, "head_centre", "proximal"), roles.side);
  // The radial styloid is on the radius when there is one, else on the distal bone.
  const BoneSpec& rs_bone = joint.radius >= 0 ? spec.anatomy.bones[static_cast<std::size_t>(joint.radius)] : dist;
  const Eigen::Vector3d rs_B = landmark(rs_bone, "radial_styloid", "forearm");
  const Eigen::Isometry3d X_WD0 = dist.X_WB;
  joint.p_D_radial_styloid = X_WD0.inverse() * (rs_bone.X_WB * rs_B);
  joint.p_R_radial_styloid = rs_B;
  const Eigen::Vector3d elbow_centre_D = X_WD0.inverse() * (prox.X_WB * joint.X_PA.translation());
  joint.p_D_track = landmark(dist, "ulnar_styloid", "forearm");
  joint.X_DF = analysis::forearm_frame(joint.p_D_track, joint.p_D_radial_styloid, elbow_centre_D, roles.side);
  joint.p_P_centre = roles.centre_P.allFinite() ? roles.centre_P : Eigen::Vector3d(joint.X_PA.translation());
  joint.p_D_centre = X_WD0.inverse() * (prox.X_WB * joint.p_P_centre);
  if (!spec.anatomy.bones[static_cast<std::size_t>(joint.proximal)].fixed)
    throw InputError("bones." + prox.name + ".fixed: the proximal bone must be fixed (the analysis measures the others against it)");
}

// Tissue i of the spec, its slack length from its path at the initial pose.
Tissue tissue(const JointSpec& spec, const Model& model, std::size_t i) {
  const TissueSpec& ts = spec.anatomy.tissues[i];
  const std::string where = (ts.kind == TissueKind::muscle ? "muscles." : "ligaments.") + ts.name;
  for (std::size_t j = 0; j < i; ++j)
    if (spec.anatomy.tissues[j].name == ts.name) throw InputError(where + ": the name '" + ts.name + "' is used twice");
  auto attach = [&](const PointSpec& p, const char* key) {
    const int b = bone_index(spec, p.bone, where + "." + key);
    if (!p.p_B.allFinite()) throw InputError(where + "." + key + ": point must be finite");
    return Attachment{b, p.p_B};
  };
  Tissue t;
  t.name = ts.name;
  t.kind = ts.kind;
  t.origin = attach(ts.origin, "origin");
  t.insertion = attach(ts.insertion, "insertion");
  if (t.origin.body == t.insertion.body)
    throw InputError(where + ": origin and insertion are both on '" + ts.origin.bone + "'; a tissue within one rigid bone cannot act");
  for (std::size_t k = 0; k < ts.via.size(); ++k) t.via.push_back(attach(ts.via[k], "via"));
  const std::vector<Eigen::Vector3d> path = initial_path(model, t);
  double length = 0;
  for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  if (!(length > 0)) throw InputError(where + ": origin and insertion coincide");
  if (ts.segments < 1) throw InputError(where + ".segments: must be >= 1, got " + std::to_string(ts.segments));
  t.nodes = ts.segments - 1;
  t.node_radius_m = ts.node_radius_m;
  t.node_mass_kg = ts.node_mass_kg;
  t.node_damping = ts.node_damping;
  t.stiffness_N_per_m = ts.stiffness_N_per_m;
  t.damping_Ns_per_m = ts.damping_Ns_per_m;
  t.max_isometric_force_N = ts.max_isometric_force_N;
  if (!(ts.toe_strain >= 0) || !(ts.toe_strain < 1)) throw InputError(where + ".toe_strain: must be in [0, 1), got " + std::to_string(ts.toe_strain));
  t.toe_strain = ts.toe_strain;
  if (spec.model == JointModel::dynamic && spec.dynamic.chains == DynamicChains::whole_length && t.nodes > 0) {
    t.whole_length = true;
    t.chain_spacing_N_per_m = spec.equilibrium.wrap_spacing_N_per_m;
    t.chain_regularisation_N_per_m = spec.equilibrium.wrap_regularisation_N_per_m;
  }
  if (t.kind == TissueKind::muscle && spec.muscle_tone > 0) t.activation.points = {{0.0, spec.muscle_tone}};
  if (ts.slack_length_m > 0) t.slack_length_m = ts.slack_length_m;
  else if (ts.reference_strain > -1.0) t.slack_length_m = length / (1.0 + ts.reference_strain);
  else throw InputError(where + ".reference_strain: must be > -1, got " + std::to_string(ts.reference_strain));
  return t;
}

// The least cartilage-to-cartilage gap at the initial pose: every shell sphere against every
// other bone's contact mesh (signed distances, so a centre however deep inside counts) and
// against the bulk. ProcessError where bone surfaces themselves cross. The signed distances it
// needed are kept in joint.contact_distance_B.
double initial_gap(Joint& joint, const std::vector<TriMesh>& contact_meshes) {
  const JointSpec& spec = joint.spec;
  const Model& model = joint.model;
  joint.contact_distance_B.resize(spec.anatomy.bones.size() + spec.anatomy.bulk.size());
  double gap = std::numeric_limits<double>::infinity();
  std::vector<double> bs_cartilage;
  for (const auto& bs : spec.anatomy.bones) bs_cartilage.push_back(bs.cartilage_m);
  for (std::size_t i = 0; i < model.bodies.size(); ++i) {
    const Body& b = model.bodies[i];
    if (b.shape.kind != ShapeKind::sphere_shell) continue;
    Eigen::MatrixX3d centres_W(b.shape.centres_B.rows(), 3);
    for (Eigen::Index k = 0; k < centres_W.rows(); ++k) centres_W.row(k) = (b.X_WB * Eigen::Vector3d(b.shape.centres_B.row(k).transpose())).transpose();
    for (const BulkSpec& bulk : spec.anatomy.bulk) {
      const Eigen::Vector3d axis = (bulk.to_m - bulk.from_m).normalized();
      const double length = (bulk.to_m - bulk.from_m).norm();
      for (Eigen::Index k = 0; k < centres_W.rows(); ++k) {
        const Eigen::Vector3d d = centres_W.row(k).transpose() - bulk.from_m;
        const double along = std::clamp(d.dot(axis), 0.0, length);
        if ((d - along * axis).norm() < bulk.radius_m + b.shape.radius_m)
          throw ProcessError("bone '" + b.name + "' starts inside bulk '" + bulk.name + "': move or shrink the bulk");
      }
    }
    for (std::size_t j = 0; j < spec.anatomy.bones.size(); ++j) {
      if (j == i) continue;
      if (!joint.contact_distance_B[j]) joint.contact_distance_B[j] = std::make_shared<const mesh::SignedDistance>(contact_meshes[j]);
      const Eigen::Isometry3d X_JW = model.bodies[j].X_WB.inverse();
      Eigen::MatrixX3d centres_J(centres_W.rows(), 3);
      for (Eigen::Index k = 0; k < centres_W.rows(); ++k) centres_J.row(k) = (X_JW * Eigen::Vector3d(centres_W.row(k).transpose())).transpose();
      const double other_cartilage = spec.anatomy.bones[j].cartilage_m;
      // Signed: a centre however deep inside the other bone counts as inside.
      const std::vector<double> d = joint.contact_distance_B[j]->values(centres_J);
      for (Eigen::Index k = 0; k < centres_W.rows(); ++k) {
        const auto ku = static_cast<std::size_t>(k);
        const double g = d[ku] - b.shape.radius_m - other_cartilage;
        gap = std::min(gap, g);
        // Cartilage layers may start compressed; the bone surfaces themselves must not cross.
        const double bone_gap = g + bs_cartilage[i] + other_cartilage;
        if (bone_gap < 0) {
          std::ostringstream msg;
          msg << "bones '" << b.name << "' and '" << model.bodies[j].name << "' interpenetrate at the initial pose: bone surfaces overlap by " << -bone_gap * 1e3
              << " mm (at " << (centres_W.row(k) * 1e3) << " mm): move the bone";
          throw ProcessError(msg.str());
        }
      }
    }
  }
  return std::isfinite(gap) ? gap : 0.0;
}

}  // namespace

std::vector<ContactBone> contact_bones(const JointSpec& spec, int distal) {
  const auto& bones = spec.anatomy.bones;
  std::vector<std::size_t> moving;
  if (distal >= 0 && !bones[static_cast<std::size_t>(distal)].fixed) moving.push_back(static_cast<std::size_t>(distal));
  for (std::size_t b = 0; b < bones.size(); ++b)
    if (!bones[b].fixed && static_cast<int>(b) != distal) moving.push_back(b);
  std::vector<ContactBone> out;
  for (const std::size_t a : moving) {
    ContactBone c{a, {}};
    for (std::size_t b = 0; b < bones.size(); ++b)
      if (b != a && (bones[b].fixed || b < a)) c.against.push_back(b);
    out.push_back(std::move(c));
  }
  return out;
}

mesh::implant::Placement proximal_placement(const JointSpec& spec) {
  const BoneSpec* bone = nullptr;
  for (const auto& b : spec.anatomy.bones)
    if (b.name == spec.anatomy.roles.proximal) bone = &b;
  if (!bone) throw InputError("joint: no proximal bone '" + spec.anatomy.roles.proximal + "'");
  for (const char* l : {"medial_epicondyle", "lateral_epicondyle", "head_centre"})
    if (!bone->landmarks_B.count(l)) throw InputError("bones." + bone->name + ".landmarks_mm: placing the implant needs '" + std::string(l) + "'");
  if (!spec.anatomy.roles.centre_P.allFinite()) throw InputError("joint.centre_mm: placing the implant needs the joint centre on the flexion axis");
  const Eigen::Vector3d c = spec.anatomy.roles.centre_P;
  const Eigen::Vector3d lateral = bone->landmarks_B.at("lateral_epicondyle") - bone->landmarks_B.at("medial_epicondyle");
  const Eigen::Vector3d proximal = bone->landmarks_B.at("head_centre") - c;
  const bool right = spec.anatomy.roles.side == analysis::Side::right;
  const Eigen::Vector3d anterior = right ? proximal.cross(lateral) : lateral.cross(proximal);
  return mesh::implant::placement_from_axes(c, lateral, proximal, anterior);
}

namespace {

// Whether joint_surfaces shapes this bone's cartilage.
bool shapes_cartilage(const BoneSpec& bs) { return !bs.fixed && bs.conforming.enabled && !bs.contact_mesh; }

// The proximal frame's Z through the joint centre (world frame) of a joint whose frames are set.
FlexionAxis frame_axis(const Joint& frames, const std::vector<BoneSpec>& bones) {
  const Eigen::Isometry3d& X_WP = bones[static_cast<std::size_t>(frames.proximal)].X_WB;
  return FlexionAxis{X_WP * frames.p_P_centre, (X_WP.linear() * frames.X_PA.linear().col(2)).normalized()};
}

// A joint holding only `spec` and the frames set_frames derives from it.
Joint frames_of(const JointSpec& spec) {
  Joint frames;
  frames.spec = spec;
  set_frames(frames);
  return frames;
}

}  // namespace

std::vector<AxisAttachment> place_on_axis(JointSpec& spec, const FlexionAxis& axis_W) {
  std::vector<AxisAttachment> moved;
  const Eigen::Vector3d u = axis_W.direction.normalized();
  for (TissueSpec& ts : spec.anatomy.tissues) {
    const std::string where = (ts.kind == TissueKind::muscle ? "muscles." : "ligaments.") + ts.name;
    auto place = [&](PointSpec& p, const std::string& key) {
      if (!p.on_axis) return;
      const BoneSpec& bone = spec.anatomy.bones[static_cast<std::size_t>(bone_index(spec, p.bone, where + "." + key))];
      const Eigen::Vector3d w = bone.X_WB * p.p_B;
      const Eigen::Vector3d on = axis_W.point + u.dot(w - axis_W.point) * u;
      p.p_B = bone.X_WB.inverse() * on;
      p.on_axis = false;
      moved.push_back({where + "." + key, (on - w).norm()});
    };
    place(ts.origin, "origin");
    place(ts.insertion, "insertion");
    for (std::size_t k = 0; k < ts.via.size(); ++k) place(ts.via[k], "via[" + std::to_string(k) + "]");
  }
  return moved;
}

std::vector<BoneSurfaces> joint_surfaces(const JointSpec& spec, std::vector<CartilageReport>* reports, CartilageAxis* fitted) {
  const auto& bones = spec.anatomy.bones;
  std::vector<BoneSurfaces> out;
  // A fixed bone's smooth articular surface, installed on it; its flexion axis (world frame).
  std::optional<FlexionAxis> surface_axis;
  for (const BoneSpec& bs : bones) {
    const ArticularSurface& as = bs.articular_surface;
    if (!bs.installs_articular_surface()) {
      out.push_back(bone_surfaces(bs, surfaces_model(spec)));
      continue;
    }
    if (bs.name != spec.anatomy.roles.proximal)
      throw InputError("bones." + bs.name + ".articular_surface: only the proximal bone's (" + spec.anatomy.roles.proximal + ") is placed");
    const mesh::implant::Family& family = mesh::implant::family(as.family);
    const mesh::implant::Placement placement = proximal_placement(spec);
    mesh::implant::MakeOptions mo;
    mo.edge_m = as.edge_m;
    BoneSpec installed = bs;
    installed.mesh = std::make_shared<const TriMesh>(
        mesh::implant::install(mesh::read_mesh(bs.mesh_file, bs.units), bs.name, family, as.values, placement, mo).bone);
    out.push_back(bone_surfaces(installed, surfaces_model(spec)));
    Eigen::Vector3d p_I, d_I;
    if (family.flexion_axis(as.values, p_I, d_I)) surface_axis = FlexionAxis{bs.X_WB * placement.to_bone(p_I), (bs.X_WB.linear() * placement.A_BI * d_I).normalized()};
  }
  if (reports) reports->assign(bones.size(), CartilageReport{});
  if (fitted) *fitted = CartilageAxis{};
  if (std::none_of(bones.begin(), bones.end(), shapes_cartilage)) {
    // Nothing shaped: the joint's axis is the proximal frame's, and nothing is measured.
    if (fitted) fitted->axis = frame_axis(frames_of(spec), bones);
    return out;
  }

  // The flexion axis (the proximal frame's Z through the joint centre, world frame) and the
  // flexion of the spec's pose, from which the arc turns the forearm.
  const Joint frames = frames_of(spec);
  std::vector<BodyState> s(bones.size());
  for (std::size_t i = 0; i < bones.size(); ++i) s[i].X_WB = bones[i].X_WB;
  const double flexion0 = flexion_of(frames, s).angle;
  const Eigen::Isometry3d& X_WP = bones[static_cast<std::size_t>(frames.proximal)].X_WB;
  const FlexionAxis frame = frame_axis(frames, bones);

  // Partners are measured on their whole surfaces with their constant layers (how the contact
  // sees them: the samples of one bone press on the field of the other).
  std::vector<std::unique_ptr<mesh::SignedDistance>> distance(bones.size());
  auto distance_of = [&](std::size_t b) -> const mesh::SignedDistance* {
    if (!distance[b]) distance[b] = std::make_unique<mesh::SignedDistance>(*out[b].surface);
    return distance[b].get();
  };
  std::vector<ShapedBone> shaped_bones;
  std::vector<std::size_t> index;
  for (const ContactBone& cb : contact_bones(spec, frames.distal)) {
    const std::size_t a = cb.bone;
    const BoneSpec& bs = bones[a];
    if (!shapes_cartilage(bs)) continue;
    ShapedBone sb;
    sb.contact = out[a].contact.get();
    sb.region = &bs.articular;
    sb.nominal_m = bs.cartilage_m;
    sb.settings = bs.conforming;
    sb.where = "bones." + bs.name + ".conforming_cartilage";
    sb.X_WB = bs.X_WB;
    sb.turns_rad = arc_turns(bs.conforming, flexion0, sb.where);
    for (const std::size_t b : cb.against) sb.partners.push_back({distance_of(b), bones[b].cartilage_m, bones[b].X_WB, bones[b].fixed});
    shaped_bones.push_back(std::move(sb));
    index.push_back(a);
  }
  // One axis for the forearm: fitted to the bones that ask for it. A bone that gives its own
  // turns about that; the first such is reported when none asks for a fit.
  using Axis = ConformingCartilage::Axis;
  auto given_axis = [&](const ShapedBone& sb) {
    return FlexionAxis{X_WP * sb.settings.axis_P.point, (X_WP.linear() * sb.settings.axis_P.direction).normalized()};
  };
  std::vector<ShapedBone> fitting, giving;
  for (const ShapedBone& sb : shaped_bones) {
    if (sb.settings.axis == Axis::fit) fitting.push_back(sb);
    if (sb.settings.axis == Axis::given) giving.push_back(sb);
  }
  CartilageAxis axis;
  axis.axis = frame;
  if (!fitting.empty()) {
    // The smooth articular surface's own axis when it has one; else the fitted one.
    axis = surface_axis ? axis_spread(fitting, *surface_axis, frame, CartilageAxis::Source::articular_surface) : fit_flexion_axis(fitting, frame);
  } else if (!giving.empty()) {
    axis = axis_spread(giving, given_axis(giving.front()), frame, CartilageAxis::Source::spec);
  }
  if (fitted) *fitted = axis;
  for (std::size_t k = 0; k < shaped_bones.size(); ++k) {
    const ShapedBone& sb = shaped_bones[k];
    const FlexionAxis about = sb.settings.axis == Axis::fit ? axis.axis : sb.settings.axis == Axis::given ? given_axis(sb) : frame;
    CartilageReport report;
    out[index[k]].contact = std::make_shared<const TriMesh>(conform_cartilage(sb, about, report));
    if (reports) (*reports)[index[k]] = report;
  }
  return out;
}

Joint build_joint(const JointSpec& spec, Progress& progress) {
  Joint joint;
  joint.spec = spec;
  Model& model = joint.model;
  model.gravity_W = spec.gravity_W;
  model.solver = spec.dynamic.solver;
  if (spec.anatomy.bones.empty()) throw InputError("bones: a joint needs at least one bone");

  std::vector<TriMesh> contact_meshes;  // body frame
  {
    auto step = progress.step("build joint");
    for (std::size_t i = 0; i < spec.anatomy.bones.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (spec.anatomy.bones[j].name == spec.anatomy.bones[i].name) throw InputError("bones: the name '" + spec.anatomy.bones[i].name + "' is used twice");
    const std::vector<BoneSurfaces> all = joint_surfaces(spec, &joint.cartilage, &joint.cartilage_axis);
    for (std::size_t i = 0; i < spec.anatomy.bones.size(); ++i) {
      const BoneSpec& bs = spec.anatomy.bones[i];
      const BoneSurfaces& surfaces = all[i];
      ShellFidelity fidelity;
      Body body = bone_body(bs, surfaces, fidelity);
      joint.shell_spheres.push_back(bs.fixed ? 0 : static_cast<int>(body.shape.centres_B.rows()));
      joint.shell_fidelity.push_back(fidelity);
      joint.contact_faces.push_back(static_cast<int>(surfaces.contact->num_faces()));
      joint.surface_B.push_back(surfaces.surface);
      joint.contact_B.push_back(surfaces.contact);
      joint.contact_distance_B.push_back(bs.derived && bs.derived->describes(bs, surfaces_model(spec)) ? bs.derived->contact_distance() : nullptr);
      contact_meshes.push_back(*surfaces.contact);
      model.bodies.push_back(std::move(body));
      step.update(static_cast<double>(i + 1) / spec.anatomy.bones.size());
    }
  }
  for (const BulkSpec& bulk : spec.anatomy.bulk) {
    model.bodies.push_back(bulk_body(bulk, model));
    joint.shell_spheres.push_back(0);
    joint.shell_fidelity.emplace_back();
    joint.cartilage.emplace_back();
    joint.contact_faces.push_back(0);
    joint.surface_B.emplace_back();
    joint.contact_B.emplace_back();
    joint.contact_distance_B.emplace_back();
    contact_meshes.emplace_back();
  }
  set_frames(joint);
  joint.axis_attachments = place_on_axis(joint.spec, joint.cartilage_axis.axis);
  for (std::size_t i = 0; i < joint.spec.anatomy.tissues.size(); ++i) model.tissues.push_back(tissue(joint.spec, model, i));
  for (std::size_t g = 0; g < spec.active.groups.size(); ++g)
    for (const auto& name : spec.active.groups[g].muscles) {
      bool found = false;
      for (const auto& t : model.tissues) found = found || (t.name == name && t.kind == TissueKind::muscle);
      if (!found) throw InputError("protocols.flexion_active.groups[" + std::to_string(g) + "].muscles: no muscle named '" + name + "'");
    }
  check_model(model);
  joint.initial_gap_m = initial_gap(joint, contact_meshes);
  if (spec.model == JointModel::dynamic && spec.dynamic.contact == DynamicContact::elastic_foundation) {
    // The bones (and bulk) meet through the elastic foundation alone; their shells stay for the
    // tissue nodes.
    const std::vector<double> bands = node_bands(joint);
    ArticularContact contact(joint, bands);
    for (const ContactPair& pr : contact.pairs()) model.no_collision.push_back({pr.a, contact.body_of(pr)});
    // The tissue nodes meet the bones at the same fields, as the equilibrium model's do.
    for (std::size_t b = 0; b < bands.size(); ++b)
      if (bands[b] > 0) model.bodies[b].node_surface = contact.shared_field(static_cast<int>(b));
    model.force_fields.push_back(std::make_shared<ElasticContactField>(std::move(contact), spec.dynamic.contact_damping_s));
  }
  return joint;
}

FlexionReading flexion_of(const Joint& joint, const std::vector<BodyState>& s) {
  const auto p = static_cast<std::size_t>(joint.proximal), d = static_cast<std::size_t>(joint.distal);
  const Eigen::Isometry3d X_WA = s[p].X_WB * joint.X_PA;
  const Eigen::Isometry3d X_WF = s[d].X_WB * joint.X_DF;
  const analysis::JointAngles a = analysis::joint_angles(X_WA.linear().transpose() * X_WF.linear(), joint.spec.anatomy.roles.side);
  return {a.flexion, (s[d].w_W - s[p].w_W).dot(flexion_axis(joint, s))};
}

double centre_displacement_m(const Joint& joint, const Eigen::Isometry3d& X_WP, const Eigen::Isometry3d& X_WD) {
  return (X_WD * joint.p_D_centre - X_WP * joint.p_P_centre).norm();
}

Eigen::Vector3d flexion_axis(const Joint& joint, const std::vector<BodyState>& s) {
  const Eigen::Vector3d z_W = (s[static_cast<std::size_t>(joint.proximal)].X_WB * joint.X_PA).linear().col(2);
  const Eigen::Vector3d y_W = (s[static_cast<std::size_t>(joint.distal)].X_WB * joint.X_DF).linear().col(1);
  const double c = z_W.dot(y_W);
  if (1.0 - c * c < 1e-6) return z_W;  // the forearm along the flexion axis: no flexion to drive apart from its turn
  return (z_W - c * y_W) / (1.0 - c * c);
}

}  // namespace arthro::sim

namespace arthro::sim {

PronationReading pronation_of(const Joint& joint, const std::vector<BodyState>& s) {
  if (joint.radius < 0) return {};
  const auto d = static_cast<std::size_t>(joint.distal), r = static_cast<std::size_t>(joint.radius);
  const Eigen::Isometry3d X_WF = s[d].X_WB * joint.X_DF;
  const Eigen::Vector3d ref_F = joint.X_DF.inverse() * joint.p_D_radial_styloid;
  PronationReading out;
  out.p_W = s[r].X_WB * joint.p_R_radial_styloid;
  out.angle = analysis::pronation_angle(X_WF, out.p_W, ref_F, joint.spec.anatomy.roles.side);
  out.gradient_W = analysis::pronation_angle_gradient(X_WF, out.p_W, ref_F, joint.spec.anatomy.roles.side);
  auto velocity = [&](std::size_t k) {
    return Eigen::Vector3d(s[k].v_W_com + s[k].w_W.cross(out.p_W - s[k].X_WB * joint.model.bodies[k].p_B_com));
  };
  out.rate = out.gradient_W.dot(velocity(r)) - out.gradient_W.dot(velocity(d));
  return out;
}

}  // namespace arthro::sim
