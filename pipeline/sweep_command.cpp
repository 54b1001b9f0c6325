#include "pipeline/sweep_command.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/read_file.h"
#include "common/sha256.h"
#include "common/version.h"
#include "pipeline/internal/point_study.h"
#include "pipeline/parameter_table.h"

namespace arthro::pipeline {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace internal;

namespace {

// A sweep: the study's objective at each row of a parameter table (its columns are the free
// parameters; the others keep the study's start values).
struct SweepSetup {
  PointStudy points;
  std::vector<std::string> names;  ///< row names, in table order
};

SweepSetup sweep_setup(const StudyConfig& config, const std::string& table, Progress& progress) {
  SweepSetup w;
  PointStudy& s = w.points;
  s.study = prepare(config, progress);
  const auto& family = *s.study.family;
  const ParameterTable t = read_parameter_table(table, family, s.study.start);
  optimize::ObjectiveSettings os = config.objective;
  os.free = t.columns;
  s.objective = std::make_unique<optimize::ImplantObjective>(s.study.spec, s.study.placement, os, optimize::Targets{s.study.native}, s.study.start);
  const auto params = family.parameters();
  for (const int i : s.objective->free()) {
    const auto& p = params[static_cast<std::size_t>(i)];
    s.design.factors.push_back({p.name, p.lower, p.upper, s.study.start[static_cast<std::size_t>(i)]});
  }
  for (const ParameterRow& row : t.rows) {
    std::vector<double> x;
    for (const int i : s.objective->free()) x.push_back(row.values[static_cast<std::size_t>(i)]);
    s.design.points.push_back(x);
    w.names.push_back(row.name);
  }
  s.outputs = kTerms;
  s.design.hash = sha256_hex("sweep\n" + read_file(table, "parameter table") + s.study.hash);
  return w;
}

// sweep.csv: one row per table row, in table order: name, status, the free parameters, every term.
void write_sweep_csv(const fs::path& file, const SweepSetup& w, const std::vector<std::vector<double>>& y) {
  const PointStudy& s = w.points;
  std::string csv = "name,status";
  for (const auto& f : s.design.factors) csv += "," + f.name;
  for (const auto& o : s.outputs) csv += "," + o;
  csv += "\n";
  for (std::size_t i = 0; i < s.design.points.size(); ++i) {
    const bool ok = std::any_of(y[i].begin(), y[i].end(), [](double v) { return std::isfinite(v); });
    csv += point_row(w.names[i], s.design.points[i], y[i], ok ? "ok" : "failed");
  }
  write_file_atomic(file, csv);
}

}  // namespace

int run_sweep(const SweepOptions& o, Verbosity verbosity) {
  check_shard_inputs(o.shard, o.jobs, o.out);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const SweepSetup w = sweep_setup(read_study_config(o.config), o.table, progress);
  prepare_out(o.out);
  const fs::path out(o.out);
  json report = evaluate_shard(w.points, out, o.shard, o.jobs, "sweep", progress, verbosity);
  report["command"] = "sweep";
  report["model"] = sim::joint_model_name(w.points.study.spec.model);
  report["rows"] = w.names.size();
  if (optimize::parse_shard(o.shard).count == 1) {
    write_sweep_csv(out / "sweep.csv", w, shard_outputs(w.points, out / report["shard_file"].get<std::string>()));
    report["sweep_file"] = "sweep.csv";
  }
  finish_report(report, progress, out / "sweep.json", o.json_path);
  if (report["points_failed"].get<int>() > 0) {
    say(verbosity, std::to_string(report["points_failed"].get<int>()) + " rows failed (status in the shard file)");
    return 1;
  }
  return 0;
}

int run_sweep_merge(const SweepMergeOptions& o, Verbosity verbosity) {
  check_merge_inputs(o.shards, o.out, "sweep merge");
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const SweepSetup w = sweep_setup(read_study_config(o.config), o.table, progress);
  MergedPoints m = merge_points(w.points, o.shards, "sweep merge", o.out);
  write_sweep_csv(fs::path(o.out) / "sweep.csv", w, m.y);
  m.report["rows"] = w.names.size();
  m.report["sweep_file"] = "sweep.csv";
  finish_report(m.report, progress, fs::path(o.out) / "sweep.json", o.json_path);
  return 0;
}

}  // namespace arthro::pipeline
