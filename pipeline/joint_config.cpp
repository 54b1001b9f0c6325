#include "pipeline/joint_config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "common/read_file.h"
#include "common/units.h"
#include "pipeline/config.h"
#include "pipeline/implant_config.h"
#include "pipeline/internal/yaml_reader.h"

namespace arthro::pipeline {

namespace {

using internal::kInf;
using internal::Reader;

constexpr double kMm = 1e-3;

sim::PointSpec point(Reader r) {
  sim::PointSpec p;
  p.bone = r.required_text("bone");
  p.p_B = r.vec3("point_mm", kMm);
  p.on_axis = r.boolean("on_axis", false);
  r.done();
  return p;
}

sim::BoneSpec bone(Reader r, const std::filesystem::path& base) {
  sim::BoneSpec b;
  b.name = r.required_text("name");
  std::filesystem::path mesh = r.required_text("mesh");
  b.mesh_file = mesh.is_relative() ? base / mesh : mesh;
  b.units = parse_length_unit(r.text("units", "mm"), r.at("units"));
  b.fixed = r.boolean("fixed", false);
  b.density_kg_per_m3 = r.number("density_kg_per_m3", b.density_kg_per_m3, 1.0, 30000.0);
  b.mass_kg = r.number("mass_kg", 0.0, 0.0, 1000.0);
  Eigen::Vector3d position = Eigen::Vector3d::Zero(), rotation = Eigen::Vector3d::Zero();
  if (r.has("position_mm")) position = r.vec3("position_mm", kMm);
  if (r.has("rotation_deg")) rotation = r.vec3("rotation_deg", M_PI / 180.0);
  // Body-fixed X-Y-Z angles, the OpenSim convention.
  b.X_WB = Eigen::Translation3d(position) * Eigen::AngleAxisd(rotation.x(), Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(rotation.y(), Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(rotation.z(), Eigen::Vector3d::UnitZ());
  b.contact_faces = r.integer("contact_faces", b.contact_faces, 0, 10000000);
  b.cartilage_m = r.number("cartilage_mm", b.cartilage_m / kMm, 0.0, 20.0) * kMm;
  b.cartilage_modulus_Pa = r.number("cartilage_modulus_MPa", b.cartilage_modulus_Pa * 1e-6, 1e-3, 1e5) * 1e6;
  b.cartilage_poisson_ratio = r.number("cartilage_poisson_ratio", b.cartilage_poisson_ratio, 0.0, 0.499);
  b.shell_spacing_m = r.number("shell_spacing_mm", 0.0, 0.0, 100.0) * kMm;
  b.shell_sphere_radius_m = r.number("shell_sphere_radius_mm", 0.0, 0.0, 50.0) * kMm;
  b.material.friction = r.number("friction", 0.0, 0.0, 10.0);
  b.material.restitution = r.number("restitution", 0.0, 0.0, 1.0);
  b.linear_damping = r.number("linear_damping", 0.0, 0.0, 0.99);
  b.angular_damping = r.number("angular_damping", 0.0, 0.0, 0.99);
  auto regions = [&](const char* key, sim::ContactRegion& region) {
    for (const YAML::Node& s : r.list(key)) {
      Reader sr(s, r.file(), r.at(key));
      const Eigen::Vector3d c = sr.vec3("centre_mm", kMm);
      const double radius = sr.required_number("radius_mm", 1e-3, 1e4) * kMm;
      sr.done();
      region.spheres.push_back({c, radius});
    }
  };
  regions("articular_mm", b.articular);
  regions("shaft_mm", b.shaft);
  b.shaft_spacing_m = r.number("shaft_spacing_mm", b.shaft_spacing_m / kMm, 0.1, 100.0) * kMm;
  if (r.has_child("articular_surface")) {
    if (!b.fixed) r.fail(r.raw("articular_surface"), "articular_surface", "only a fixed bone's articular surface is replaced by a fitted one");
    Reader ar = r.child("articular_surface");
    const std::filesystem::path file = ar.required_text("parameters");
    b.articular_surface.file = file.is_relative() ? base / file : file;
    const ImplantParameters params = read_implant_parameters(b.articular_surface.file);
    b.articular_surface.family = params.family;
    b.articular_surface.values = params.values;
    b.articular_surface.edge_m = ar.number("edge_mm", b.articular_surface.edge_m / kMm, 0.2, 5.0) * kMm;
    ar.done();
  }
  if (r.has_child("conforming_cartilage")) {
    if (b.fixed) r.fail(r.raw("conforming_cartilage"), "conforming_cartilage", "only a moving bone's cartilage is shaped (to the fixed bone it meets)");
    Reader cr = r.child("conforming_cartilage");
    sim::ConformingCartilage& c = b.conforming;
    c.enabled = true;
    c.clearance_m = cr.number("clearance_mm", c.clearance_m / kMm, 0.0, 5.0) * kMm;
    c.min_m = cr.number("min_mm", c.min_m / kMm, 0.01, 10.0) * kMm;
    c.max_m = cr.number("max_mm", c.max_m / kMm, 0.01, 10.0) * kMm;
    if (c.max_m < c.min_m) cr.fail(cr.raw("max_mm"), "max_mm", "must be at least min_mm (" + std::to_string(c.min_m / kMm) + ")");
    const std::vector<double> arc = cr.numbers("flexion_deg", {c.flexion_lo_rad * 180.0 / M_PI, c.flexion_hi_rad * 180.0 / M_PI}, -90.0, 200.0);
    if (arc.size() != 2 || !(arc[1] > arc[0])) cr.fail(cr.raw("flexion_deg"), "flexion_deg", "expected [start, end] with end > start (degrees)");
    c.flexion_lo_rad = arc[0] * M_PI / 180.0;
    c.flexion_hi_rad = arc[1] * M_PI / 180.0;
    c.step_rad = cr.number("step_deg", c.step_rad * 180.0 / M_PI, 0.1, 30.0) * M_PI / 180.0;
    c.congruence_m = cr.number("congruence_mm", c.congruence_m / kMm, 0.01, 10.0) * kMm;
    if (cr.has_child("axis") && cr.raw("axis").IsMap()) {
      // The axis itself, in the proximal bone's frame (as simulate reports a fitted one).
      Reader ar = cr.child("axis");
      c.axis = sim::ConformingCartilage::Axis::given;
      c.axis_P.point = ar.vec3("point_mm", kMm);
      c.axis_P.direction = ar.vec3("direction", 1.0);
      if (!(c.axis_P.direction.norm() > 1e-9)) ar.fail(ar.raw("direction"), "direction", "must not be zero");
      c.axis_P.direction.normalize();
      ar.done();
    } else {
      const std::string axis = cr.text("axis", "fit");
      if (axis != "fit" && axis != "frame") cr.fail(cr.raw("axis"), "axis", "expected fit, frame or {point_mm, direction}, got '" + axis + "'");
      c.axis = axis == "fit" ? sim::ConformingCartilage::Axis::fit : sim::ConformingCartilage::Axis::frame;
    }
    c.cut_bone = cr.boolean("cut_bone", c.cut_bone);
    c.fill_bone_m = cr.number("fill_bone_mm", c.fill_bone_m / kMm, 0.0, 10.0) * kMm;
    cr.done();
  }
  if (r.has_child("landmarks_mm")) {
    const YAML::Node lm = r.raw("landmarks_mm");
    if (!lm.IsMap()) r.fail(lm, "landmarks_mm", "expected a mapping of name: [x, y, z]");
    for (const auto& entry : lm) {
      const std::string name = entry.first.as<std::string>();
      b.landmarks_B[name] = r.vec3_of(entry.second, "landmarks_mm." + name, kMm);
    }
  }
  r.done();
  return b;
}

sim::TissueSpec tissue(Reader r, sim::TissueKind kind) {
  sim::TissueSpec t;
  t.kind = kind;
  t.name = r.required_text("name");
  if (!r.has_child("origin")) r.missing("origin");
  t.origin = point(r.child("origin"));
  if (!r.has_child("insertion")) r.missing("insertion");
  t.insertion = point(r.child("insertion"));
  for (const YAML::Node& v : r.list("via")) t.via.push_back(point(Reader(v, r.file(), r.at("via"))));
  t.stiffness_N_per_m = r.required_number("stiffness_N_per_mm", 0.0, 1e5) / kMm;
  const bool slack = r.has("slack_length_mm"), strain = r.has("reference_strain");
  if (slack == strain) r.fail(YAML::Node(), "", "give exactly one of slack_length_mm and reference_strain");
  if (slack) t.slack_length_m = r.required_number("slack_length_mm", 1e-3, 1e4) * kMm;
  else t.reference_strain = r.required_number("reference_strain", -0.5, 1.0);
  t.damping_Ns_per_m = r.number("damping_Ns_per_mm", 0.0, 0.0, 1e3) / kMm;
  t.toe_strain = r.number("toe_strain", 0.0, 0.0, 0.5);
  t.segments = r.integer("segments", 1, 1, 200);
  t.node_radius_m = r.number("node_radius_mm", t.node_radius_m / kMm, 0.01, 20.0) * kMm;
  t.node_mass_kg = r.number("node_mass_g", t.node_mass_kg * 1e3, 1e-3, 1e4) * 1e-3;
  t.node_damping = r.number("node_damping", 0.0, 0.0, 0.99);
  if (r.has("wrap")) t.wrap = r.boolean("wrap", false);
  if (kind == sim::TissueKind::muscle) t.max_isometric_force_N = r.number("max_force_N", 0.0, 0.0, 1e5);
  r.done();
  return t;
}

// --set a.b.c=value onto the YAML tree; list items are matched by their name.
void apply_set(YAML::Node root, const std::string& set, const std::string& file) {
  const auto eq = set.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError("--set " + set + ": expected key=value");
  const std::string key = set.substr(0, eq), value = set.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  YAML::Node node = root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!node.IsMap()) throw InputError(file, "", "--set " + key + ": '" + (i ? parts[i - 1] : key) + "' is not a mapping");
    YAML::Node next = node[parts[i]];
    if (!next) throw InputError(file, "", "--set " + key + ": no key '" + parts[i] + "' in the spec");
    if (next.IsSequence()) {
      ++i;
      YAML::Node found;
      bool any = false;
      for (auto item : next)
        if (item.IsMap() && item["name"] && item["name"].Scalar() == parts[i]) found.reset(item), any = true;
      if (!any) throw InputError(file, "", "--set " + key + ": no item named '" + parts[i] + "' in '" + parts[i - 1] + "'");
      if (i + 1 == parts.size()) throw InputError("--set " + key + ": name a key of '" + parts[i] + "'");
      node.reset(found);
      continue;
    }
    node.reset(next);
  }
  if (!node.IsMap()) throw InputError("--set " + key + ": '" + (parts.size() > 1 ? parts[parts.size() - 2] : key) + "' is not a mapping");
  try {
    node[parts.back()] = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw InputError("--set " + key + ": value '" + value + "' is not valid YAML: " + e.msg);
  }
}

}  // namespace

sim::JointSpec load_joint_spec_text(const std::string& text, const std::string& name, const std::filesystem::path& base,
                                    const std::vector<std::string>& sets) {
  YAML::Node root = internal::load_yaml(text, name);
  if (!root.IsMap()) throw InputError(name, "line 1", "a joint spec is a mapping (name, bones, ligaments, muscles, joint, protocols)");
  sim::JointSpec spec;
  internal::guard_yaml(name, [&] {
    for (const auto& s : sets) apply_set(root, s, name);
    Reader r(root, name, "");
    spec.name = r.text("name", "joint");
    const std::string side = r.text("side", "right");
    if (side == "right") spec.anatomy.roles.side = sim::analysis::Side::right;
    else if (side == "left") spec.anatomy.roles.side = sim::analysis::Side::left;
    else r.fail(r.raw("side"), "side", "expected right or left, got '" + side + "'");
    spec.muscle_tone = r.number("muscle_tone", 0.0, 0.0, 1.0);
    if (r.has("model")) {
      const std::string model = r.text("model", "dynamic");
      if (model != "dynamic" && model != "equilibrium") r.fail(r.raw("model"), "model", "expected equilibrium or dynamic, got '" + model + "'");
      spec.model = model == "equilibrium" ? sim::JointModel::equilibrium : sim::JointModel::dynamic;
    }
    {
      Reader e = r.child("equilibrium");
      sim::EquilibriumSettings& es = spec.equilibrium;
      constexpr double d = M_PI / 180.0;
      es.flexion_step_rad = e.number("flexion_step_deg", es.flexion_step_rad / d, 0.01, 30.0) * d;
      es.force_tolerance_N = e.number("force_tolerance_N", es.force_tolerance_N, 1e-12, 1.0);
      es.moment_tolerance_Nm = e.number("moment_tolerance_Nm", es.moment_tolerance_Nm, 1e-12, 1.0);
      es.max_iterations = e.integer("max_iterations", es.max_iterations, 1, 10000);
      es.field_spacing_m = e.number("field_spacing_mm", es.field_spacing_m / kMm, 0.05, 5.0) * kMm;
      if (e.has("contact_law")) {
        const std::string law = e.text("contact_law", "linear");
        if (law != "linear" && law != "nonlinear") e.fail(e.raw("contact_law"), "contact_law", "expected linear or nonlinear, got '" + law + "'");
        es.contact_law = law == "nonlinear" ? sim::ContactLawKind::nonlinear : sim::ContactLawKind::linear;
      }
      es.wrap = e.boolean("wrap", es.wrap);
      es.wrap_regularisation_N_per_m = e.number("wrap_regularisation_N_per_m", es.wrap_regularisation_N_per_m, 1e-6, 1e3);
      es.wrap_spacing_N_per_m = e.number("wrap_spacing_N_per_m", es.wrap_spacing_N_per_m, 0.0, 1e6);
      es.node_contact_stiffness_N_per_m = e.number("node_contact_stiffness_N_per_m", es.node_contact_stiffness_N_per_m, 1.0, 1e12);
      e.done();
    }
    if (r.has("gravity_m_per_s2")) spec.gravity_W = r.vec3("gravity_m_per_s2", 1.0);
    {
      Reader s = r.child("solver");
      sim::SolverSettings& ss = spec.dynamic.solver;
      ss.time_step_s = s.number("time_step_s", ss.time_step_s, 1e-6, 0.05);
      ss.iterations = s.integer("iterations", ss.iterations, 1, 10000);
      ss.erp = s.number("erp", ss.erp, 0.0, 1.0);
      ss.length_scale = s.number("length_scale", ss.length_scale, 1.0, 1000.0);
      ss.max_kinetic_energy_J = s.number("max_kinetic_energy_J", ss.max_kinetic_energy_J, 1e-6, 1e9);
      if (s.has("contact")) {
        const std::string contact = s.text("contact", "shell");
        if (contact != "shell" && contact != "elastic_foundation")
          s.fail(s.raw("contact"), "contact", "expected shell or elastic_foundation, got '" + contact + "'");
        spec.dynamic.contact = contact == "shell" ? sim::DynamicContact::shell : sim::DynamicContact::elastic_foundation;
      }
      spec.dynamic.contact_damping_s = s.number("contact_damping_s", spec.dynamic.contact_damping_s, 0.0, 1.0);
      if (s.has("chains")) {
        const std::string chains = s.text("chains", "segments");
        if (chains != "segments" && chains != "whole_length")
          s.fail(s.raw("chains"), "chains", "expected segments or whole_length, got '" + chains + "'");
        spec.dynamic.chains = chains == "segments" ? sim::DynamicChains::segments : sim::DynamicChains::whole_length;
      }
      s.done();
    }
    {
      Reader o = r.child("output");
      spec.output.rate_hz = o.number("rate_hz", spec.output.rate_hz, 1.0, 1e6);
      o.done();
    }
    const std::vector<YAML::Node> bones = r.list("bones");
    if (bones.empty()) r.missing("bones");
    for (const auto& b : bones) spec.anatomy.bones.push_back(bone(Reader(b, name, "bones"), base));
    for (const auto& node : r.list("bulk")) {
      Reader br(node, name, "bulk");
      sim::BulkSpec b;
      b.name = br.required_text("name");
      b.from_m = br.vec3("from_mm", kMm);
      b.to_m = br.vec3("to_mm", kMm);
      b.radius_m = br.required_number("radius_mm", 0.01, 1000.0) * kMm;
      br.done();
      spec.anatomy.bulk.push_back(b);
    }
    for (const auto& t : r.list("ligaments")) spec.anatomy.tissues.push_back(tissue(Reader(t, name, "ligaments"), sim::TissueKind::ligament));
    for (const auto& t : r.list("muscles")) spec.anatomy.tissues.push_back(tissue(Reader(t, name, "muscles"), sim::TissueKind::muscle));
    {
      if (!r.has_child("joint")) r.missing("joint");
      Reader j = r.child("joint");
      spec.anatomy.roles.proximal = j.required_text("proximal");
      spec.anatomy.roles.distal = j.required_text("distal");
      spec.anatomy.roles.radius = j.text("radius", "");
      if (j.has("centre_mm")) spec.anatomy.roles.centre_P = j.vec3("centre_mm", kMm);
      spec.anatomy.roles.max_displacement_m = j.number("max_displacement_mm", spec.anatomy.roles.max_displacement_m / kMm, 0.1, 1000.0) * kMm;
      j.done();
    }
    Reader p = r.child("protocols");
    {
      Reader s = p.child("settle");
      spec.settle.duration_s = s.number("duration_s", spec.settle.duration_s, 0.0, 1e4);
      s.done();
    }
    {
      Reader s = p.child("flexion_passive");
      sim::PassiveSettings& ps = spec.passive;
      constexpr double d = M_PI / 180.0;
      ps.max_flexion_rad = s.number("max_flexion_deg", ps.max_flexion_rad / d, -90.0, 200.0) * d;
      ps.min_flexion_rad = s.number("min_flexion_deg", ps.min_flexion_rad / d, -90.0, 200.0) * d;
      ps.speed_rad_per_s = s.number("speed_deg_per_s", ps.speed_rad_per_s / d, 1e-3, 1e4) * d;
      ps.hold_s = s.number("hold_s", ps.hold_s, 0.0, 1e4);
      ps.servo.stiffness_Nm_per_rad = s.number("servo_stiffness_Nm_per_deg", ps.servo.stiffness_Nm_per_rad * d, 0.0, 1e4) / d;
      ps.servo.damping_Nms_per_rad = s.number("servo_damping_Nms_per_deg", ps.servo.damping_Nms_per_rad * d, 0.0, 1e4) / d;
      ps.servo.max_torque_Nm = s.number("max_torque_Nm", ps.servo.max_torque_Nm, 0.0, 1e4);
      ps.pronation.stiffness_Nm_per_rad = s.number("pronation_hold_Nm_per_deg", ps.pronation.stiffness_Nm_per_rad * d, 0.0, 1e4) / d;
      ps.pronation.damping_Nms_per_rad = s.number("pronation_hold_damping_Nms_per_deg", ps.pronation.damping_Nms_per_rad * d, 0.0, 1e4) / d;
      ps.pronation.max_torque_Nm = s.number("pronation_hold_max_torque_Nm", ps.pronation.max_torque_Nm, 0.0, 1e4);
      s.done();
    }
    {
      Reader s = p.child("flexion_active");
      spec.active.duration_s = s.number("duration_s", spec.active.duration_s, 0.0, 1e4);
      const std::vector<YAML::Node> groups = s.list("groups");
      for (std::size_t g = 0; g < groups.size(); ++g) {
        Reader gr(groups[g], name, s.at("groups[" + std::to_string(g) + "]"));
        sim::ActivationGroup group;
        group.muscles = gr.names("muscles");
        if (group.muscles.empty()) gr.missing("muscles");
        for (const YAML::Node& pt : gr.list("activation")) {
          if (!pt.IsSequence() || pt.size() != 2) gr.fail(pt, "activation", "expected [time_s, activation] pairs");
          const double t = gr.vec_item(pt[0], "activation"), a = gr.vec_item(pt[1], "activation");
          if (!(a >= 0.0 && a <= 1.0)) gr.fail(pt, "activation", "activation must be in [0, 1], got " + pt[1].Scalar());
          if (!group.activation.points.empty() && !(t > group.activation.points.back().first)) gr.fail(pt, "activation", "times must increase");
          group.activation.points.push_back({t, a});
        }
        if (group.activation.points.empty()) gr.missing("activation");
        gr.done();
        spec.active.groups.push_back(std::move(group));
      }
      s.done();
    }
    {
      Reader s = p.child("laxity");
      spec.laxity.loads_N = s.numbers("loads_N", spec.laxity.loads_N, 1e-6, 1e4);
      spec.laxity.landmark = s.text("landmark", spec.laxity.landmark);
      spec.laxity.ramp_s = s.number("ramp_s", spec.laxity.ramp_s, 0.0, 1e3);
      s.done();
    }
    p.done();
    r.done();
  });
  return spec;
}

sim::JointSpec load_joint_spec(const std::filesystem::path& file, const std::vector<std::string>& sets) {
  return load_joint_spec_text(read_file(file, "joint spec file"), file.string(), file.parent_path(), sets);
}

}  // namespace arthro::pipeline
