#include "pipeline/implant_commands.h"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/sha256.h"
#include "common/units.h"
#include "common/version.h"
#include "export/overhang.h"
#include "export/printability.h"
#include "export/write_part.h"
#include "pipeline/implant_config.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/report.h"

namespace arthro::pipeline {

using nlohmann::json;

int run_implant_defaults(const ImplantDefaultsOptions& o) {
  std::fputs(implant_defaults_yaml(mesh::implant::family(o.family)).c_str(), stdout);
  return 0;
}

int run_implant_make(const ImplantMakeOptions& o, Verbosity verbosity) {
  check_output(o.out, o.params);
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.params);
  exporter::part_format(o.out, o.ascii);
  if (!(o.edge_mm >= 0.05 && o.edge_mm <= 5)) throw InputError("--edge-mm must be in [0.05, 5], got " + std::to_string(o.edge_mm));
  if (o.max_overhang_deg != 0 && !(o.max_overhang_deg > 0 && o.max_overhang_deg < 90))
    throw InputError("--max-overhang-deg must be in (0, 90), got " + std::to_string(o.max_overhang_deg));
  if (o.build_direction.size() != 3) throw InputError("--build-direction takes three numbers X Y Z");
  if (!(o.min_overhang_area_mm2 >= 0)) throw InputError("--min-overhang-area-mm2 must be >= 0");
  const auto profile = resolve_profile(o.profile);
  const LengthUnit out_unit = parse_length_unit(o.out_units, "--out-units");

  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const ImplantParameters params = read_implant_parameters(o.params);
  const auto& family = mesh::implant::family(params.family);
  TriMesh implant;
  {
    auto step = progress.step("make");
    mesh::implant::MakeOptions make;
    make.edge_m = o.edge_mm * 1e-3;
    implant = family.make(params.values, make);
  }
  exporter::PrintCheck check;
  {
    auto step = progress.step("check");
    check = exporter::check_printable(implant, profile ? &*profile : nullptr);
  }
  const std::string hash = mesh::implant::parameter_hash(family, params.values);
  json report = {{"command", "implant make"}, {"arthro_version", kVersion}, {"family", family.name()}, {"parameter_hash", hash}};
  json values = json::object();
  const auto spec = family.parameters();
  for (std::size_t i = 0; i < spec.size(); ++i) values[spec[i].name] = params.values[i];
  report["parameters"] = values;
  report["result"] = check_json(check, profile ? &*profile : nullptr);
  report["closed_manifold"] = check.topology.closed_manifold();
  report["self_intersections"] = check.self_intersections;
  report["volume_mm3"] = round_to(check.volume_m3 * 1e9, 6);
  std::string overhang_failure;
  if (o.max_overhang_deg != 0) {
    auto step = progress.step("overhangs");
    const Eigen::Vector3d up(o.build_direction[0], o.build_direction[1], o.build_direction[2]);
    const exporter::OverhangCheck oc = exporter::check_overhangs(implant, up, o.max_overhang_deg * M_PI / 180);
    json regions = json::array();
    int failing = 0;
    for (const auto& r : oc.regions) {
      const bool fails = r.area_m2 * 1e6 >= o.min_overhang_area_mm2;
      failing += fails;
      regions.push_back({{"faces", r.faces}, {"area_mm2", round_to(r.area_m2 * 1e6, 4)}, {"flattest_deg", round_to(r.flattest_rad * 180 / M_PI, 3)},
                         {"at_mm", {round_to(r.p_m.x() * 1e3, 3), round_to(r.p_m.y() * 1e3, 3), round_to(r.p_m.z() * 1e3, 3)}}, {"fails", fails}});
      if (fails && overhang_failure.empty())
        overhang_failure = std::to_string(oc.region_count) + " unsupported overhang region(s) flatter than " + std::to_string(o.max_overhang_deg) +
                           " deg, the largest " + std::to_string(r.area_m2 * 1e6) + " mm^2 at (" + std::to_string(r.p_m.x() * 1e3) + ", " +
                           std::to_string(r.p_m.y() * 1e3) + ", " + std::to_string(r.p_m.z() * 1e3) + ") mm: turn the part (--build-direction) or allow support";
    }
    report["overhangs"] = {{"max_overhang_deg", o.max_overhang_deg},
                           {"build_direction", {up.normalized().x(), up.normalized().y(), up.normalized().z()}},
                           {"area_mm2", round_to(oc.area_m2 * 1e6, 4)},
                           {"region_count", oc.region_count},
                           {"regions", regions},
                           {"ok", failing == 0}};
  }
  if (!check.solid()) {
    // A family member that is not a solid is a bug in the family, not in the user's file.
    add_steps(report, progress);
    if (!o.json_path.empty()) write_json(o.json_path, report);
    throw ProcessError(o.params + ": the " + family.name() + " mesh is not a valid solid (" + check.problems() + "); no file written");
  }
  if (!overhang_failure.empty()) {
    add_steps(report, progress);
    report["output"] = nullptr;
    if (!o.json_path.empty()) write_json(o.json_path, report);
    throw ProcessError(o.params + ": " + overhang_failure + " (no file written)");
  }
  if (!check.printable()) {
    add_steps(report, progress);
    report["output"] = nullptr;
    if (!o.json_path.empty()) write_json(o.json_path, report);
    throw ProcessError(o.params + ": the implant breaks the " + profile->name + " profile: " + violations_text(check) + " (no file written)");
  }
  {
    auto step = progress.step("write");
    exporter::PartWriteOptions w;
    w.unit = out_unit;
    w.ascii_stl = o.ascii;
    w.parameter_hash = hash;
    w.name = family.name();
    exporter::write_part(o.out, implant, w);
  }
  report["output"] = {{"file", o.out}, {"units", o.out_units}, {"sha256", sha256_file(o.out)}};
  add_steps(report, progress);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  if (verbosity != Verbosity::quiet && o.json_path != "-")
    std::fprintf(stderr, "%s: %s, %lld faces, %.1f mm^3, parameter hash %.16s\n", o.out.c_str(), family.name().c_str(),
                 static_cast<long long>(check.faces), check.volume_m3 * 1e9, hash.c_str());
  return 0;
}

}  // namespace arthro::pipeline
