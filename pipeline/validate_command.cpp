#include "pipeline/validate_command.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/plot.h"
#include "common/version.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/report.h"
#include "sim/validation.h"

namespace arthro::pipeline {

namespace {

using nlohmann::json;
using Overrides = std::map<std::string, std::vector<double>>;

Overrides parse_sets(const std::vector<std::string>& sets) {
  Overrides out;
  for (const std::string& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError("--set " + s + ": expected key=value");
    const std::string key = s.substr(0, eq);
    std::vector<double> values;
    std::size_t pos = eq + 1;
    while (true) {
      const auto comma = s.find(',', pos);
      const std::string item = s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
      char* end = nullptr;
      const double v = std::strtod(item.c_str(), &end);
      if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v)) throw InputError("--set " + s + ": '" + item + "' is not a finite number");
      values.push_back(v);
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
    if (out.count(key)) throw InputError("--set " + key + ": given twice");
    out[key] = values;
  }
  return out;
}

json metric_json(const sim::Metric& m) {
  return {{"name", m.name},         {"case", m.case_label},       {"value", m.value},       {"expected", m.expected},
          {"error_rel", m.error_rel}, {"tolerance", m.tolerance}, {"pass", m.pass},         {"informational", m.informational},
          {"note", m.note}};
}

std::string trim_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

int run_validate(const ValidateOptions& o, Verbosity verbosity) {
  std::vector<std::string> scenes;
  if (o.scene == "all") scenes = sim::scene_names();
  else {
    sim::scene_parameters(o.scene);  // InputError for an unknown scene
    scenes = {o.scene};
  }
  if (o.list_keys) {
    for (const auto& scene : scenes) {
      std::printf("%s:\n", scene.c_str());
      for (const auto& p : sim::scene_parameters(scene)) {
        std::string defaults;
        for (double v : p.defaults) defaults += (defaults.empty() ? "" : ",") + trim_number(v);
        std::printf("  %-28s %-14s %s%s\n", p.key.c_str(), defaults.c_str(), p.doc.c_str(), p.list ? " (list: one case each)" : "");
      }
    }
    return 0;
  }
  const Overrides all = parse_sets(o.sets);
  // Each key goes to the scenes that have it; a key no selected scene has is an error.
  std::map<std::string, Overrides> per_scene;
  for (const auto& [key, values] : all) {
    bool used = false;
    for (const auto& scene : scenes)
      for (const auto& p : sim::scene_parameters(scene))
        if (p.key == key) per_scene[scene][key] = values, used = true;
    if (!used) {
      const std::string known = o.scene == "all" ? "no scene has it" : "scene '" + o.scene + "' has no such key";
      throw InputError("--set " + key + ": " + known + " (see arthro validate --keys)");
    }
  }
  std::string plots_dir = o.plots_dir;
  if (plots_dir.empty() && !o.json_path.empty() && o.json_path != "-") plots_dir = std::filesystem::path(o.json_path).parent_path().string();
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, "");
  std::error_code ec;
  if (!o.plots_dir.empty() && !std::filesystem::is_directory(o.plots_dir, ec)) throw InputError(o.plots_dir, "", "plots folder does not exist");
  const std::string stem = !o.json_path.empty() && o.json_path != "-" ? std::filesystem::path(o.json_path).stem().string() : "validate";
  const bool write_plots = !o.plots_dir.empty() || (!o.json_path.empty() && o.json_path != "-");

  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  std::vector<sim::SceneResult> results;
  for (const auto& scene : scenes) results.push_back(sim::run_scene(scene, per_scene[scene], progress));

  json report;
  report["command"] = "validate";
  report["arthro_version"] = kVersion;
  report["scenes"] = json::array();
  bool all_pass = true;
  int failed = 0;
  std::vector<std::pair<std::string, std::string>> plot_files;
  for (const auto& r : results) {
    json scene = {{"name", r.name}, {"model", r.model}, {"pass", r.pass()}, {"steps", r.steps}, {"simulated_s", round_to(r.sim_seconds, 6)}};
    json params = json::object();
    for (const auto& [k, v] : r.parameters) params[k] = v.size() == 1 ? json(v.front()) : json(v);
    scene["parameters"] = params;
    scene["metrics"] = json::array();
    for (const auto& m : r.metrics) {
      scene["metrics"].push_back(metric_json(m));
      if (!m.pass) ++failed;
    }
    json plots = json::array();
    for (const auto& p : r.plots) {
      const std::string file = (std::filesystem::path(plots_dir) / (stem + "." + r.name + "." + p.name + ".svg")).string();
      if (write_plots) plot_files.emplace_back(file, plot_svg(p)), plots.push_back(file);
    }
    scene["plots"] = plots;
    all_pass = all_pass && r.pass();
    report["scenes"].push_back(scene);
  }
  report["all_pass"] = all_pass;
  add_steps(report, progress);

  for (const auto& [file, svg] : plot_files) write_file_atomic(file, svg);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  if (o.json_path != "-") {
    std::printf("%-14s %-26s %-32s %14s %14s %10s %9s  %s\n", "scene", "case", "metric", "value", "expected", "error_rel", "tolerance", "pass");
    for (const auto& r : results)
      for (const auto& m : r.metrics)
        std::printf("%-14s %-26s %-32s %14.7g %14.7g %10.2e %9.1e  %s\n", r.name.c_str(), m.case_label.c_str(), m.name.c_str(), m.value, m.expected, m.error_rel,
                    m.tolerance, m.informational ? "info" : (m.pass ? "pass" : "FAIL"));
  }
  if (!all_pass) {
    if (verbosity != Verbosity::quiet) std::fprintf(stderr, "arthro: validation failed: %d metric(s) out of tolerance\n", failed);
    return 1;
  }
  return 0;
}

}  // namespace arthro::pipeline
