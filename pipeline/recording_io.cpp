#include "pipeline/recording_io.h"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/csv.h"
#include "common/error.h"
#include "common/number_text.h"
#include "common/version.h"
#include "pipeline/internal/recording_json.h"

namespace arthro::pipeline {

using nlohmann::json;

namespace {

void put(std::string& out, double v) { append_number(out, v); }

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
json pose(const Eigen::Isometry3d& X) {
  json r = json::array();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.push_back(X.linear()(i, j));
  return {{"translation_m", vec(X.translation())}, {"rotation_row_major", r}};
}

const char* kind_name(sim::TissueKind k) { return k == sim::TissueKind::muscle ? "muscle" : "ligament"; }

std::vector<std::string> frame_columns(const sim::JointMeta& m) {
  std::vector<std::string> c = {"time_s", "kinetic_energy_J", "contacts", "servo_torque_Nm", "servo_target_rad"};
  for (const auto& b : m.bodies)
    for (const char* s : {"_x_m", "_y_m", "_z_m", "_qw", "_qx", "_qy", "_qz", "_vx_m_per_s", "_vy_m_per_s", "_vz_m_per_s", "_wx_rad_per_s", "_wy_rad_per_s",
                          "_wz_rad_per_s"})
      c.push_back(b + s);
  for (const auto& t : m.tissues)
    for (const char* s : {"_length_m", "_tension_N", "_activation", "_ux", "_uy", "_uz", "_fx_origin_N", "_fy_origin_N", "_fz_origin_N",
                          "_fx_insertion_N", "_fy_insertion_N", "_fz_insertion_N"})
      c.push_back(t.name + s);
  return c;
}

// Per tissue, how many points its path has between origin and insertion in this run (via
// points or chain nodes; the same in every frame).
std::vector<std::size_t> path_points(const sim::JointMeta& m, const sim::Run& run) {
  std::vector<std::size_t> n(m.tissues.size(), 0);
  if (run.recording.frames.empty()) return n;
  for (std::size_t t = 0; t < n.size() && t < run.recording.frames.front().tissues.size(); ++t) n[t] = run.recording.frames.front().tissues[t].p_W_nodes.size();
  for (const sim::State& s : run.recording.frames)
    for (std::size_t t = 0; t < n.size() && t < s.tissues.size(); ++t)
      if (s.tissues[t].p_W_nodes.size() != n[t]) throw ProcessError("run '" + run.name + "': tissue '" + m.tissues[t].name + "' changes its number of path points");
  return n;
}

// The path points' columns after the frame columns: TISSUE_pK_x_m, _y_m, _z_m (K from 1).
std::vector<std::string> path_columns(const sim::JointMeta& m, const std::vector<std::size_t>& points) {
  std::vector<std::string> c;
  for (std::size_t t = 0; t < m.tissues.size() && t < points.size(); ++t)
    for (std::size_t k = 1; k <= points[t]; ++k)
      for (const char* s : {"_x_m", "_y_m", "_z_m"}) {
        std::ostringstream name;
        name << m.tissues[t].name << "_p" << k << s;
        c.push_back(name.str());
      }
  return c;
}

std::string frames_csv(const sim::JointMeta& m, const sim::Run& run) {
  std::string out;
  auto cols = frame_columns(m);
  const std::vector<std::size_t> points = path_points(m, run);
  for (const auto& c : path_columns(m, points)) cols.push_back(c);
  for (std::size_t i = 0; i < cols.size(); ++i) out += (i ? "," : "") + cols[i];
  out += '\n';
  for (std::size_t f = 0; f < run.recording.frames.size(); ++f) {
    const sim::State& s = run.recording.frames[f];
    std::vector<double> row = {s.time_s, s.kinetic_energy_J, static_cast<double>(s.contacts), run.servo_torque_Nm[f], run.servo_target_rad[f]};
    for (const auto& b : s.bodies) {
      const Eigen::Quaterniond q(b.X_WB.linear());
      for (double v : {b.X_WB.translation().x(), b.X_WB.translation().y(), b.X_WB.translation().z(), q.w(), q.x(), q.y(), q.z(), b.v_W_com.x(),
                       b.v_W_com.y(), b.v_W_com.z(), b.w_W.x(), b.w_W.y(), b.w_W.z()})
        row.push_back(v);
    }
    for (const auto& t : s.tissues)
      for (double v : {t.length_m, t.tension_N, t.activation, t.u_W_insertion.x(), t.u_W_insertion.y(), t.u_W_insertion.z(), t.f_W_origin.x(),
                       t.f_W_origin.y(), t.f_W_origin.z(), t.f_W_insertion.x(), t.f_W_insertion.y(), t.f_W_insertion.z()})
        row.push_back(v);
    for (const auto& t : s.tissues)
      for (const Eigen::Vector3d& p : t.p_W_nodes)
        for (int k = 0; k < 3; ++k) row.push_back(p[k]);
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (i) out += ',';
      if (std::isnan(row[i])) out += "nan";
      else put(out, row[i]);
    }
    out += '\n';
  }
  return out;
}

std::string contact_header() { return "time_s,body_a,body_b,x_m,y_m,z_m,nx,ny,nz,penetration_m,force_N"; }
const std::vector<std::string>& contact_columns() {
  static const std::vector<std::string> columns = parse_csv(contact_header(), "contacts").header;
  return columns;
}

std::string contacts_csv(const sim::JointMeta& m, const sim::Run& run) {
  std::string out = contact_header() + "\n";
  for (const sim::State& s : run.recording.frames)
    for (const auto& c : s.body_contacts) {
      put(out, s.time_s);
      out += ',' + m.bodies[static_cast<std::size_t>(c.body_a)] + ',' + m.bodies[static_cast<std::size_t>(c.body_b)];
      for (double v : {c.p_W.x(), c.p_W.y(), c.p_W.z(), c.n_W.x(), c.n_W.y(), c.n_W.z(), c.penetration_m, c.force_N}) {
        out += ',';
        put(out, v);
      }
      out += '\n';
    }
  return out;
}

// json helpers that name the key on error.
const json& at(const json& j, const char* key, const std::string& file) {
  if (!j.is_object() || !j.contains(key)) throw InputError(file, "", "missing key '" + std::string(key) + "'");
  return j.at(key);
}
std::string str(const json& j, const char* key, const std::string& file) {
  const json& v = at(j, key, file);
  if (!v.is_string()) throw InputError(file, "", "key '" + std::string(key) + "': expected a string");
  return v.get<std::string>();
}
double num(const json& j, const char* key, const std::string& file) {
  const json& v = at(j, key, file);
  if (!v.is_number()) throw InputError(file, "", "key '" + std::string(key) + "': expected a number");
  return v.get<double>();
}
Eigen::Vector3d vec_of(const json& j, const char* key, const std::string& file) {
  const json& v = at(j, key, file);
  if (!v.is_array() || v.size() != 3) throw InputError(file, "", "key '" + std::string(key) + "': expected [x, y, z]");
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) {
    if (!v[static_cast<std::size_t>(k)].is_number()) throw InputError(file, "", "key '" + std::string(key) + "': expected numbers");
    out[k] = v[static_cast<std::size_t>(k)].get<double>();
  }
  return out;
}
Eigen::Isometry3d pose_of(const json& j, const char* key, const std::string& file) {
  const json& p = at(j, key, file);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = vec_of(p, "translation_m", file);
  const json& r = at(p, "rotation_row_major", file);
  if (!r.is_array() || r.size() != 9) throw InputError(file, "", "key '" + std::string(key) + ".rotation_row_major': expected 9 numbers");
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) X.linear()(i, k) = r[static_cast<std::size_t>(3 * i + k)].get<double>();
  return X;
}

int body_of(const sim::JointMeta& m, const std::string& name, const std::string& where) {
  if (name.empty()) return -1;
  for (std::size_t i = 0; i < m.bodies.size(); ++i)
    if (m.bodies[i] == name) return static_cast<int>(i);
  throw InputError(where, "", "names no body: '" + name + "'");
}

}  // namespace

void write_recording(const std::filesystem::path& dir, const sim::JointMeta& m, const std::vector<sim::Run>& runs, const json& extra) {
  json j = extra;
  j["arthro_version"] = kVersion;
  j["joint"] = m.joint_name;
  j["protocol"] = m.protocol;
  j["side"] = m.side == sim::analysis::Side::right ? "right" : "left";
  j["gravity_m_per_s2"] = vec(m.gravity_W);
  json bodies = json::array();
  for (std::size_t i = 0; i < m.bodies.size(); ++i) {
    bodies.push_back({{"name", m.bodies[i]}, {"fixed", static_cast<bool>(m.fixed[i])}, {"mass_kg", m.mass_kg[i]}, {"com_m", vec(m.p_B_com[i])}});
    if (i < m.bulk.size() && m.bulk[i]) bodies.back()["bulk"] = true;
  }
  j["bodies"] = bodies;
  auto name_of = [&](int b) { return b < 0 ? std::string() : m.bodies[static_cast<std::size_t>(b)]; };
  j["roles"] = {{"proximal", name_of(m.proximal)}, {"distal", name_of(m.distal)}, {"radius", name_of(m.radius)}};
  j["frames"] = {{"X_PA", pose(m.X_PA)},
                 {"X_DF", pose(m.X_DF)},
                 {"p_D_track_m", vec(m.p_D_track)},
                 {"p_D_centre_m", vec(m.p_D_centre)},
                 {"p_R_radial_styloid_m", vec(m.p_R_radial_styloid)},
                 {"p_D_radial_styloid_m", vec(m.p_D_radial_styloid)}};
  j["servo_targets_rad"] = {{"max", m.max_flexion_target_rad}, {"min", m.min_flexion_target_rad}};
  json tissues = json::array();
  for (const auto& t : m.tissues)
    tissues.push_back({{"name", t.name},
                       {"kind", kind_name(t.kind)},
                       {"origin", {{"body", name_of(t.origin.body)}, {"p_B_m", vec(t.origin.p_B)}}},
                       {"insertion", {{"body", name_of(t.insertion.body)}, {"p_B_m", vec(t.insertion.p_B)}}}});
  j["tissues"] = tissues;
  json list = json::array();
  for (const auto& run : runs) {
    json entry = {{"name", run.name},
                  {"load_N", run.load_N},
                  {"settle_end_s", run.settle_end_s},
                  {"time_step_s", run.recording.time_step_s},
                  {"frames", run.recording.frames.size()},
                  {"file", run.name + ".csv"},
                  {"contacts_file", run.name + "_contacts.csv"},
                  {"path_points", path_points(m, run)}};
    // The equilibrium model's solves, per frame: how each pose was found and how unique it is.
    if (!run.solves.empty()) {
      json it = json::array(), f = json::array(), mo = json::array(), ev = json::array();
      for (const auto& sv : run.solves) {
        it.push_back(sv.iterations);
        f.push_back(sv.residual_N);
        mo.push_back(sv.residual_Nm);
        ev.push_back(sv.min_eigenvalue);
      }
      entry["equilibrium"] = {{"iterations", it}, {"residual_N", f}, {"residual_Nm", mo}, {"min_hessian_eigenvalue", ev}};
    }
    list.push_back(entry);
  }
  j["runs"] = list;
  for (const auto& run : runs) {
    write_file_atomic(dir / (run.name + ".csv"), frames_csv(m, run));
    write_file_atomic(dir / (run.name + "_contacts.csv"), contacts_csv(m, run));
  }
  write_file_atomic(dir / "recording.json", j.dump(1) + "\n");
}

void write_recording(const std::filesystem::path& dir, const sim::JointMeta& meta, const std::vector<sim::Run>& runs) {
  write_recording(dir, meta, runs, json::object());
}

LoadedRecording read_recording(const std::filesystem::path& dir) {
  const std::string file = (dir / "recording.json").string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw InputError(file, "", "no recording here (run arthro simulate --out " + dir.string() + " first)");
  std::ifstream in(file, std::ios::binary);
  LoadedRecording out;
  json parsed;
  try {
    parsed = json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(file, "byte " + std::to_string(e.byte), "not valid JSON");
  } catch (const json::exception& e) {  // a number beyond double range (out_of_range 406)
    throw InputError(file, "", std::string("not valid JSON: ") + e.what());
  }
  const json& j = parsed;
  if (j.is_object() && j.contains("model")) out.model = str(j, "model", file);
  sim::JointMeta& m = out.meta;
  try {
    m.joint_name = at(j, "joint", file).get<std::string>();
    m.protocol = at(j, "protocol", file).get<std::string>();
    m.side = at(j, "side", file).get<std::string>() == "left" ? sim::analysis::Side::left : sim::analysis::Side::right;
    m.gravity_W = vec_of(j, "gravity_m_per_s2", file);
    for (const auto& b : at(j, "bodies", file)) {
      m.bodies.push_back(at(b, "name", file).get<std::string>());
      m.fixed.push_back(at(b, "fixed", file).get<bool>());
      m.bulk.push_back(b.contains("bulk") && at(b, "bulk", file).get<bool>());  // recordings before 2026-12-24 have none
      m.mass_kg.push_back(num(b, "mass_kg", file));
      m.p_B_com.push_back(vec_of(b, "com_m", file));
    }
    const json& roles = at(j, "roles", file);
    m.proximal = body_of(m, at(roles, "proximal", file).get<std::string>(), file);
    m.distal = body_of(m, at(roles, "distal", file).get<std::string>(), file);
    m.radius = body_of(m, at(roles, "radius", file).get<std::string>(), file);
    const json& frames = at(j, "frames", file);
    m.X_PA = pose_of(frames, "X_PA", file);
    m.X_DF = pose_of(frames, "X_DF", file);
    m.p_D_track = vec_of(frames, "p_D_track_m", file);
    m.p_D_centre = vec_of(frames, "p_D_centre_m", file);
    m.p_R_radial_styloid = vec_of(frames, "p_R_radial_styloid_m", file);
    m.p_D_radial_styloid = vec_of(frames, "p_D_radial_styloid_m", file);
    m.max_flexion_target_rad = num(at(j, "servo_targets_rad", file), "max", file);
    m.min_flexion_target_rad = num(at(j, "servo_targets_rad", file), "min", file);
    for (const auto& t : at(j, "tissues", file)) {
      sim::JointMeta::TissueMeta tm;
      tm.name = at(t, "name", file).get<std::string>();
      tm.kind = at(t, "kind", file).get<std::string>() == "muscle" ? sim::TissueKind::muscle : sim::TissueKind::ligament;
      tm.origin = {body_of(m, at(at(t, "origin", file), "body", file).get<std::string>(), file), vec_of(at(t, "origin", file), "p_B_m", file)};
      tm.insertion = {body_of(m, at(at(t, "insertion", file), "body", file).get<std::string>(), file), vec_of(at(t, "insertion", file), "p_B_m", file)};
      m.tissues.push_back(tm);
    }
    if (m.proximal < 0 || m.distal < 0) throw InputError(file, "", "roles: proximal and distal must name bodies");
  } catch (const json::exception& e) {
    throw InputError(file, "", std::string("unexpected structure: ") + e.what());
  }

  for (const auto& r : at(j, "runs", file)) {
    sim::Run run;
    std::vector<std::size_t> points;
    try {
      run.name = at(r, "name", file).get<std::string>();
      run.load_N = num(r, "load_N", file);
      run.settle_end_s = num(r, "settle_end_s", file);
      run.recording.time_step_s = num(r, "time_step_s", file);
      // Recordings written before the paths were recorded have none.
      if (r.contains("path_points")) {
        const json& pp = r.at("path_points");
        if (!pp.is_array() || pp.size() != m.tissues.size())
          throw InputError(file, "", "runs." + run.name + ".path_points: expected one count per tissue (" + std::to_string(m.tissues.size()) + ")");
        for (const auto& v : pp) {
          if (!v.is_number_unsigned() || v.get<std::size_t>() > 10000)
            throw InputError(file, "", "runs." + run.name + ".path_points: '" + v.dump() + "' is not a count of path points (0 to 10000)");
          points.push_back(v.get<std::size_t>());
        }
      }
      if (r.contains("equilibrium")) {
        const json& e = r.at("equilibrium");
        const json &it = at(e, "iterations", file), &f = at(e, "residual_N", file), &mo = at(e, "residual_Nm", file), &ev = at(e, "min_hessian_eigenvalue", file);
        if (!it.is_array() || it.size() != f.size() || it.size() != mo.size() || it.size() != ev.size())
          throw InputError(file, "", "runs." + run.name + ".equilibrium: the per-frame arrays differ in length");
        for (std::size_t k = 0; k < it.size(); ++k) run.solves.push_back({it[k].get<int>(), f[k].get<double>(), mo[k].get<double>(), ev[k].get<double>()});
      }
    } catch (const json::exception& e) {
      throw InputError(file, "", std::string("runs: unexpected structure: ") + e.what());
    }
    run.recording.body_names = m.bodies;
    for (const auto& t : m.tissues) run.recording.tissue_names.push_back(t.name);
    auto cols = frame_columns(m);
    for (const auto& c : path_columns(m, points)) cols.push_back(c);
    const CsvTable table = read_csv(dir / str(r, "file", file));
    if (table.header != cols) throw InputError(table.file, "line 1", "columns do not match recording.json (" + std::to_string(cols.size()) + " expected)");
    for (std::size_t row = 0; row < table.rows.size(); ++row) {
      int c = 0;
      auto next = [&]() {
        const std::string& field = table.rows[row][static_cast<std::size_t>(c)];
        const double v = field == "nan" ? std::nan("") : table.number(row, c);
        ++c;
        return v;
      };
      sim::State s;
      s.time_s = next();
      s.kinetic_energy_J = next();
      const double contacts = next();
      if (!(contacts >= 0 && contacts <= 1e9 && contacts == std::floor(contacts)))
        throw InputError(table.file, "line " + std::to_string(table.lines[row]), "contacts: '" + table.rows[row][2] + "' is not a count");
      s.contacts = static_cast<int>(contacts);
      run.servo_torque_Nm.push_back(next());
      run.servo_target_rad.push_back(next());
      for (std::size_t b = 0; b < m.bodies.size(); ++b) {
        sim::BodyState bs;
        const double x = next(), y = next(), z = next();
        const double qw = next(), qx = next(), qy = next(), qz = next();
        Eigen::Quaterniond q(qw, qx, qy, qz);
        if (!(std::abs(q.norm() - 1.0) < 1e-6)) throw InputError(table.file, "line " + std::to_string(table.lines[row]), "body '" + m.bodies[b] + "': quaternion is not unit");
        bs.X_WB = Eigen::Translation3d(x, y, z) * q;
        for (int k = 0; k < 3; ++k) bs.v_W_com[k] = next();
        for (int k = 0; k < 3; ++k) bs.w_W[k] = next();
        s.bodies.push_back(bs);
      }
      for (std::size_t t = 0; t < m.tissues.size(); ++t) {
        sim::TissueState ts;
        ts.length_m = next();
        ts.tension_N = next();
        ts.activation = next();
        for (int k = 0; k < 3; ++k) ts.u_W_insertion[k] = next();
        for (int k = 0; k < 3; ++k) ts.f_W_origin[k] = next();
        for (int k = 0; k < 3; ++k) ts.f_W_insertion[k] = next();
        s.tissues.push_back(ts);
      }
      for (std::size_t t = 0; t < points.size(); ++t)
        for (std::size_t k = 0; k < points[t]; ++k) {
          Eigen::Vector3d p;
          for (int a = 0; a < 3; ++a) p[a] = next();
          s.tissues[t].p_W_nodes.push_back(p);
        }
      if (!std::isfinite(s.time_s)) throw InputError(table.file, "line " + std::to_string(table.lines[row]), "time_s is not finite");
      run.recording.frames.push_back(std::move(s));
    }
    // Contacts, attached to their frames by time.
    const CsvTable contacts = read_csv(dir / str(r, "contacts_file", file));
    if (contacts.header != contact_columns())
      throw InputError(contacts.file, "line 1", "columns are not " + std::to_string(contact_columns().size()) + " contact columns (" + contact_header() + ")");
    std::map<double, std::size_t> frame_at;
    for (std::size_t f = 0; f < run.recording.frames.size(); ++f) frame_at[run.recording.frames[f].time_s] = f;
    for (std::size_t row = 0; row < contacts.rows.size(); ++row) {
      const auto it = frame_at.find(contacts.number(row, 0));
      const std::string where = "line " + std::to_string(contacts.lines[row]);
      if (it == frame_at.end()) throw InputError(contacts.file, where, "time_s matches no recorded frame");
      sim::ContactPoint cp;
      cp.body_a = body_of(m, contacts.rows[row][1], contacts.file + ":" + where);
      cp.body_b = body_of(m, contacts.rows[row][2], contacts.file + ":" + where);
      for (int k = 0; k < 3; ++k) cp.p_W[k] = contacts.number(row, 3 + k);
      for (int k = 0; k < 3; ++k) cp.n_W[k] = contacts.number(row, 6 + k);
      cp.penetration_m = contacts.number(row, 9);
      cp.force_N = contacts.number(row, 10);
      run.recording.frames[it->second].body_contacts.push_back(cp);
    }
    out.runs.push_back(std::move(run));
  }
  return out;
}

}  // namespace arthro::pipeline
