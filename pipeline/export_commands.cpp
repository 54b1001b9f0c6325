#include "pipeline/export_commands.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "common/atomic_file.h"
#include "common/csv.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/read_file.h"
#include "common/sha256.h"
#include "common/units.h"
#include "common/version.h"
#include "export/batch.h"
#include "export/print_repair.h"
#include "export/write_part.h"
#include "mesh/mesh_io.h"
#include "mesh/point_cloud_io.h"
#include "pipeline/config.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/parameter_table.h"
#include "pipeline/report.h"

namespace arthro::pipeline {

namespace {


using nlohmann::json;
constexpr double kMm = 1e3;

json vec_mm(const Eigen::Vector3d& p) { return {round_to(p.x() * kMm, 6), round_to(p.y() * kMm, 6), round_to(p.z() * kMm, 6)}; }

json topology_json(const mesh::Topology& t) {
  return {{"boundary_edges", t.boundary_edges}, {"non_manifold_edges", t.non_manifold_edges}, {"non_manifold_vertices", t.non_manifold_vertices},
          {"inconsistent_edges", t.inconsistent_edges}, {"degenerate_faces", t.degenerate_faces}, {"components", t.components}};
}

}  // namespace

std::optional<exporter::ProcessProfile> resolve_profile(const ProfileOptions& o) {
  const auto override_given = o.min_wall_mm != 0 || o.min_feature_mm != 0 || o.layer_mm != 0;
  if (o.name.empty()) {
    if (override_given) throw InputError("--min-wall-mm, --min-feature-mm and --layer-mm override a profile: give --profile too");
    return std::nullopt;
  }
  exporter::ProcessProfile p = exporter::process_profile(o.name);
  if (o.min_wall_mm != 0) p.min_wall_m = o.min_wall_mm * 1e-3;
  if (o.min_feature_mm != 0) p.min_feature_m = o.min_feature_mm * 1e-3;
  if (o.layer_mm != 0) p.layer_m = o.layer_mm * 1e-3;
  exporter::check_profile(p, "--profile " + o.name);
  return p;
}

json check_json(const exporter::PrintCheck& c, const exporter::ProcessProfile* profile) {
  json j = {{"faces", c.faces},
            {"vertices", c.vertices},
            {"closed_manifold", c.topology.closed_manifold()},
            {"self_intersections", c.self_intersections},
            {"components_without_volume", c.components_without_volume},
            {"topology", topology_json(c.topology)},
            {"volume_mm3", round_to(c.volume_m3 * 1e9, 6)},
            {"area_mm2", round_to(c.area_m2 * 1e6, 6)},
            {"bbox_mm", {{"min", vec_mm(c.bbox_min_m)}, {"max", vec_mm(c.bbox_max_m)}}},
            {"solid", c.solid()},
            {"printable", c.printable()},
            {"problems", c.problems()}};
  if (profile != nullptr) {
    json violations = json::array();
    for (const auto& v : c.violations)
      violations.push_back({{"kind", v.kind}, {"thickness_mm", round_to(v.value_m * kMm, 6)}, {"limit_mm", round_to(v.limit_m * kMm, 6)},
                            {"faces", v.faces}, {"area_mm2", round_to(v.area_m2 * 1e6, 6)}, {"at_mm", vec_mm(v.p_m)}});
    j["profile"] = {{"name", profile->name},
                    {"description", profile->description},
                    {"min_wall_mm", round_to(profile->min_wall_m * kMm, 6)},
                    {"min_feature_mm", round_to(profile->min_feature_m * kMm, 6)},
                    {"layer_mm", round_to(profile->layer_m * kMm, 6)},
                    {"min_thickness_mm", std::isfinite(c.min_thickness_m) ? json(round_to(c.min_thickness_m * kMm, 6)) : json(nullptr)},
                    {"violations", violations}};
  }
  return j;
}

std::string violations_text(const exporter::PrintCheck& check) {
  std::string text;
  for (const auto& v : check.violations) {
    char line[256];
    std::snprintf(line, sizeof line, "\n  %s: %.3f mm < %.3f mm over %lld faces at (%.2f, %.2f, %.2f) mm", v.kind.c_str(), v.value_m * kMm, v.limit_m * kMm,
                  static_cast<long long>(v.faces), v.p_m.x() * kMm, v.p_m.y() * kMm, v.p_m.z() * kMm);
    text += line;
  }
  return text;
}

int run_repair(const RepairOptions& o, Verbosity verbosity) {
  check_output(o.out, o.in);
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.in);
  exporter::part_format(o.out, o.ascii);  // an unknown extension fails before any work
  if (!(o.merge_tolerance_mm >= 0) || o.merge_tolerance_mm > 1)
    throw InputError("--merge-tolerance-mm must be in [0, 1], got " + std::to_string(o.merge_tolerance_mm));
  if (!(o.min_component_fraction >= 0) || o.min_component_fraction > 1)
    throw InputError("--min-component-fraction must be in [0, 1], got " + std::to_string(o.min_component_fraction));
  if (!(o.shape_tolerance > 0) || o.shape_tolerance > 1) throw InputError("--shape-tolerance must be in (0, 1], got " + std::to_string(o.shape_tolerance));
  const std::optional<exporter::ProcessProfile> profile = resolve_profile(o.profile);
  const LengthUnit unit = parse_length_unit(o.units, "--units");
  const LengthUnit out_unit = parse_length_unit(o.out_units, "--out-units");

  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  TriMesh input;
  {
    auto step = progress.step("read");
    input = mesh::read_mesh(o.in, unit);
  }
  mesh::warn_if_unit_looks_wrong(input.V, unit, o.in, progress);

  exporter::PrintRepairConfig config;
  config.merge_tolerance_m = o.merge_tolerance_mm * 1e-3;
  config.min_component_fraction = o.min_component_fraction;
  config.fill_holes = !o.no_fill_holes;
  config.remove_self_intersections = !o.keep_self_intersections;
  config.unite_overlapping_components = !o.no_union;
  config.remove_debris = !o.keep_debris;
  config.shape_tolerance_rel = o.shape_tolerance;
  const exporter::PrintRepairReport r = exporter::repair_for_print(std::move(input), config, profile ? &*profile : nullptr, progress);
  if (r.shape_changed)
    progress.warn("the repair changed the shape beyond " + std::to_string(o.shape_tolerance * 100) + " %: volume change " +
                  (std::isfinite(r.volume_change_rel) ? std::to_string(r.volume_change_rel * 100) + " %" : "undefined (open input)") +
                  ", bounding box moved " + std::to_string(r.bbox_change_m * kMm) + " mm");

  json report = {{"command", "repair"}, {"arthro_version", kVersion}};
  report["input"] = {{"file", o.in}, {"units", o.units}, {"faces", r.input_faces}, {"vertices", r.input_vertices},
                     {"topology", topology_json(r.input_topology)}, {"closed_manifold", r.input_closed},
                     {"volume_mm3", r.input_closed ? json(round_to(r.input_volume_m3 * 1e9, 6)) : json(nullptr)},
                     {"bbox_mm", {{"min", vec_mm(r.input_bbox_min_m)}, {"max", vec_mm(r.input_bbox_max_m)}}}};
  report["fixes"] = r.fixes;
  report["result"] = check_json(r.check, profile ? &*profile : nullptr);
  report["closed_manifold"] = r.check.topology.closed_manifold();
  report["self_intersections"] = r.check.self_intersections;
  report["volume_mm3"] = round_to(r.check.volume_m3 * 1e9, 6);
  report["volume_change_rel"] = std::isfinite(r.volume_change_rel) ? json(round_to(r.volume_change_rel, 9)) : json(nullptr);
  report["bbox_change_mm"] = round_to(r.bbox_change_m * kMm, 6);
  report["shape_changed"] = r.shape_changed;
  report["printable"] = r.printable();

  const bool ok = r.printable();
  if (ok) {
    auto step = progress.step("write");
    exporter::PartWriteOptions w;
    w.unit = out_unit;
    w.ascii_stl = o.ascii;
    w.name = std::filesystem::path(o.in).stem().string();
    exporter::write_part(o.out, r.mesh, w);
    report["output"] = {{"file", o.out}, {"units", o.out_units}, {"sha256", sha256_file(o.out)}};
  } else {
    report["output"] = nullptr;
  }
  add_steps(report, progress);
  if (!o.json_path.empty()) write_json(o.json_path, report);

  if (!ok) {
    std::string why = r.check.solid() ? "it breaks the " + profile->name + " profile:" + violations_text(r.check) : "the result is not a valid solid: " + r.check.problems();
    throw ProcessError(o.in + ": cannot be repaired into a printable part; " + why + " (no file written" +
                       (o.json_path.empty() ? "; --json REPORT has the details)" : ")"));
  }
  if (verbosity != Verbosity::quiet && o.json_path != "-") {
    std::int64_t total = 0;
    for (const auto& [k, n] : r.fixes) total += n;
    const std::string change = std::isfinite(r.volume_change_rel) ? ", volume change " + std::to_string(r.volume_change_rel * 100) + " %" : "";
    std::fprintf(stderr, "%s: %lld faces, closed solid, %.3f mm^3 (%lld fixes%s)\n", o.out.c_str(), static_cast<long long>(r.check.faces),
                 r.check.volume_m3 * 1e9, static_cast<long long>(total), change.c_str());
  }
  return 0;
}

int run_export_batch(const BatchOptions& o, Verbosity verbosity) {
  if (o.jobs < 0 || o.jobs > 256) throw InputError("--jobs must be in [0, 256] (0: one per core), got " + std::to_string(o.jobs));
  if (!(o.edge_mm >= 0.05 && o.edge_mm <= 5)) throw InputError("--edge-mm must be in [0.05, 5], got " + std::to_string(o.edge_mm));
  const std::string extension = o.format == "3mf" ? ".3mf" : "." + o.format;
  exporter::part_format("x" + extension);
  const auto profile = resolve_profile(o.profile);
  const auto& family = mesh::implant::family(o.family);
  const std::vector<ParameterRow> rows = read_parameter_table(o.table, family, mesh::implant::default_values(family)).rows;

  namespace fs = std::filesystem;
  const fs::path out(o.out), records = out / "rows";
  std::error_code ec;
  fs::create_directories(records, ec);
  if (ec) throw InputError(o.out, "", "cannot create the output folder: " + ec.message());
  // A batch killed mid-write leaves its temporary files; the parts it finished are reused below.
  const int stale = remove_stale_temporaries(out) + remove_stale_temporaries(records);

  const auto params = family.parameters();
  std::vector<json> record(rows.size());
  std::vector<char> resumed(rows.size(), 0);
  exporter::VariantOptions vo;
  vo.edge_m = o.edge_mm * 1e-3;
  vo.profile = profile ? &*profile : nullptr;

  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  {
    auto step = progress.step("batch of " + std::to_string(rows.size()));
    parallel_tasks(rows.size(), [&](std::size_t i) {
      {
        const ParameterRow& row = rows[i];
        const std::string file = row.name + extension;
        const fs::path part = out / file, record_file = records / (row.name + ".json");
        const std::string hash = mesh::implant::parameter_hash(family, row.values);
        // Resume: a valid record for the same parameters whose part still has the recorded hash.
        try {
          if (fs::exists(record_file) && fs::exists(part)) {
            const json old = json::parse(read_file(record_file, "row record"));
            if (old.value("status", "") == "valid" && old.value("parameter_hash", "") == hash && old.value("file", "") == file &&
                old.value("sha256", "") == sha256_file(part)) {
              record[i] = old;
              resumed[i] = 1;
              return;
            }
          }
        } catch (const std::exception&) {
          // An unreadable or stale record is simply redone.
        }
        json r = {{"name", row.name}, {"line", row.line}, {"file", file}, {"parameter_hash", hash}};
        json values = json::object();
        for (std::size_t k = 0; k < params.size(); ++k) values[params[k].name] = row.values[k];
        r["parameters"] = values;
        try {
          const exporter::Variant v = exporter::make_variant(family, row.values, vo);
          r["faces"] = v.check.faces;
          r["volume_mm3"] = round_to(v.check.volume_m3 * 1e9, 6);
          r["min_thickness_mm"] = std::isfinite(v.min_thickness_m) ? json(round_to(v.min_thickness_m * kMm, 6)) : json(nullptr);
          r["fixes"] = v.fixes;
          r["check"] = check_json(v.check, vo.profile);
          if (!v.printable()) {
            r["status"] = "failed";
            r["reason"] = v.check.solid() ? "breaks the " + profile->name + " profile:" + violations_text(v.check) : "not a valid solid: " + v.check.problems();
            fs::remove(part, ec);
          } else {
            exporter::PartWriteOptions w;
            w.parameter_hash = hash;
            w.name = row.name;
            exporter::write_part(part, v.mesh, w);
            r["sha256"] = sha256_file(part);
            r["status"] = "valid";
          }
        } catch (const std::exception& e) {
          r["status"] = "failed";
          r["reason"] = e.what();
          fs::remove(part, ec);
        }
        write_file_atomic(record_file, r.dump(1) + "\n");
        record[i] = std::move(r);
      }
    }, static_cast<unsigned>(o.jobs));
  }

  // The manifest: table order, no timings or resume flags, so a resumed batch writes the same bytes.
  json manifest = {{"command", "export batch"}, {"arthro_version", kVersion}, {"family", family.name()}, {"table", fs::path(o.table).filename().string()},
                   {"table_sha256", sha256_file(o.table)}, {"format", o.format}, {"edge_mm", o.edge_mm}};
  if (profile) manifest["profile"] = profile->name;
  std::size_t failed = 0;
  json list = json::array();
  std::string csv = "name,file,sha256,status,faces,volume_mm3,min_thickness_mm";
  for (const auto& p : params) csv += "," + p.name;
  csv += ",reason\n";
  const auto field = [](const json& j) { return j.is_null() ? std::string() : j.is_string() ? j.get<std::string>() : j.dump(); };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const json& r = record[i];
    const bool ok = r.value("status", "") == "valid";
    failed += ok ? 0 : 1;
    json entry = {{"name", r["name"]}, {"file", ok ? r["file"] : json(nullptr)}, {"sha256", ok ? r["sha256"] : json(nullptr)}, {"status", r["status"]},
                  {"parameter_hash", r["parameter_hash"]}, {"parameters", r["parameters"]}, {"faces", r.value("faces", json(nullptr))},
                  {"volume_mm3", r.value("volume_mm3", json(nullptr))}, {"min_thickness_mm", r.value("min_thickness_mm", json(nullptr))}};
    if (!ok) entry["reason"] = r.value("reason", "");
    list.push_back(entry);
    std::string reason = ok ? "" : r.value("reason", "");
    for (char& c : reason) if (c == '"' ) c = '\'';
    for (char& c : reason) if (c == '\n') c = ' ';
    csv += field(entry["name"]) + "," + field(entry["file"]) + "," + field(entry["sha256"]) + "," + field(entry["status"]) + "," + field(entry["faces"]) + "," +
           field(entry["volume_mm3"]) + "," + field(entry["min_thickness_mm"]);
    for (const auto& p : params) csv += "," + field(r["parameters"][p.name]);
    csv += ",\"" + reason + "\"\n";
  }
  manifest["rows"] = list;
  manifest["valid"] = rows.size() - failed;
  manifest["failed"] = failed;
  manifest["all_valid"] = failed == 0;
  write_file_atomic(out / "manifest.json", manifest.dump(1) + "\n");
  write_file_atomic(out / "manifest.csv", csv);

  std::size_t reused = 0;
  for (const char r : resumed) reused += static_cast<std::size_t>(r);
  json report = {{"command", "export batch"}, {"rows", rows.size()}, {"valid", rows.size() - failed}, {"failed", failed}, {"resumed", reused},
                 {"stale_temporaries_removed", stale},
                 {"manifest", (out / "manifest.json").string()}};
  add_steps(report, progress);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  if (verbosity != Verbosity::quiet && o.json_path != "-")
    std::fprintf(stderr, "%s: %zu of %zu variants valid (%zu resumed), manifest %s\n", o.out.c_str(), rows.size() - failed, rows.size(), reused,
                 (out / "manifest.csv").string().c_str());
  if (failed > 0) {
    std::string first;
    for (std::size_t i = 0; i < rows.size() && first.empty(); ++i)
      if (record[i].value("status", "") != "valid") first = rows[i].name + " (line " + std::to_string(rows[i].line) + "): " + record[i].value("reason", "");
    throw ProcessError(std::to_string(failed) + " of " + std::to_string(rows.size()) + " variants failed; first: " + first + " (see " +
                       (out / "manifest.csv").string() + ")");
  }
  return 0;
}

}  // namespace arthro::pipeline
