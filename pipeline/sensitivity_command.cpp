#include "pipeline/sensitivity_command.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/number_text.h"
#include "common/plot.h"
#include "common/sha256.h"
#include "pipeline/implant_config.h"
#include "pipeline/internal/point_study.h"

namespace arthro::pipeline {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace internal;

namespace {

// The outputs a sensitivity study reports for each point.
std::vector<std::string> sensitivity_outputs(bool laxity) {
  std::vector<std::string> out{"cor_rms_mm", "rom_deg", "valgus_range_deg", "peak_contact_force_N"};
  if (laxity) {
    out.push_back("laxity_30_deg");
    out.push_back("laxity_90_deg");
  }
  return out;
}

// The study's design: its factors (the config's, or the free parameters) around the nominal values.
PointStudy sensitivity_points(const StudyConfig& config, Progress& progress) {
  PointStudy s;
  s.study = prepare(config, progress);
  const auto& family = *s.study.family;
  std::vector<double> nominal = s.study.start;
  if (!config.nominal.empty()) {
    const ImplantParameters p = read_implant_parameters(config.nominal);
    if (p.family != family.name()) throw InputError(config.nominal, "family", "is " + p.family + ", the study's family is " + family.name());
    nominal = p.values;
  }
  optimize::ObjectiveSettings os = config.objective;
  os.free = config.factors.empty() ? config.objective.free : config.factors;
  s.objective = std::make_unique<optimize::ImplantObjective>(s.study.spec, s.study.placement, os, optimize::Targets{s.study.native}, nominal);
  const auto params = family.parameters();
  std::vector<optimize::Factor> factors;
  const auto box = s.objective->bounds();
  for (std::size_t j = 0; j < s.objective->free().size(); ++j) {
    const auto u = static_cast<std::size_t>(s.objective->free()[j]);
    factors.push_back({params[u].name, box.lower[j], box.upper[j], nominal[u]});
  }
  s.design = optimize::make_design(factors, config.sensitivity);
  s.outputs = sensitivity_outputs(os.measure_laxity || os.weights.laxity_per_deg > 0);
  // The study hash covers the design and everything the points are evaluated on.
  s.design.hash = sha256_hex(s.design.hash + s.study.hash);
  return s;
}

json analyse_and_write(const fs::path& out, const optimize::Design& d, const std::vector<std::string>& outputs,
                       const std::vector<std::vector<double>>& y) {
  optimize::Evaluations ev{outputs, y};
  const optimize::SensitivityResult r = optimize::analyse(d, ev);
  std::string csv = "output,factor";
  const bool local = r.method == optimize::SensitivityMethod::local, morris = r.method == optimize::SensitivityMethod::morris;
  const bool pce = r.method == optimize::SensitivityMethod::pce;
  csv += local ? ",derivative,elasticity,range_effect\n" : morris ? ",mu,mu_star,mu_star_low,mu_star_high,sigma,effects\n" : ",first,first_low,first_high,total,total_low,total_high\n";
  json effects = json::array();
  auto num = [](double v) { return std::isfinite(v) ? number_text(v) : std::string("nan"); };
  auto j = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  for (const auto& e : r.effects) {
    csv += e.output + "," + e.factor;
    json je = {{"output", e.output}, {"factor", e.factor}};
    if (local) {
      csv += "," + num(e.derivative) + "," + num(e.elasticity) + "," + num(e.range_effect);
      je.update({{"derivative", j(e.derivative)}, {"elasticity", j(e.elasticity)}, {"range_effect", j(e.range_effect)}});
    } else if (morris) {
      csv += "," + num(e.mu) + "," + num(e.mu_star) + "," + num(e.mu_star_low) + "," + num(e.mu_star_high) + "," + num(e.sigma) + "," + std::to_string(e.effects);
      je.update({{"mu", j(e.mu)}, {"mu_star", j(e.mu_star)}, {"mu_star_ci", {j(e.mu_star_low), j(e.mu_star_high)}}, {"sigma", j(e.sigma)}, {"effects", e.effects}});
    } else {
      csv += "," + num(e.first) + "," + num(e.first_low) + "," + num(e.first_high) + "," + num(e.total) + "," + num(e.total_low) + "," + num(e.total_high);
      je.update({{"first", j(e.first)}, {"first_ci", {j(e.first_low), j(e.first_high)}}, {"total", j(e.total)}, {"total_ci", {j(e.total_low), j(e.total_high)}}});
    }
    csv += "\n";
    effects.push_back(je);
  }
  write_file_atomic(out / "sensitivity.csv", csv);
  json plots = json::array();
  // One chart per output: tornado (local), mu*-sigma (Morris), index bars with intervals (Sobol).
  const std::size_t k = d.factors.size();
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    const std::string file = "sensitivity_" + outputs[o] + ".svg";
    if (morris) {
      Plot plot;
      plot.name = file;
      plot.title = "Morris screening: " + outputs[o];
      plot.x_label = "mu* (per full parameter range)";
      plot.y_label = "sigma";
      for (std::size_t i = 0; i < k; ++i) {
        const auto& e = r.effects[o * k + i];
        plot.series.push_back({e.factor, {e.mu_star}, {e.sigma}, false, -1});
      }
      write_file_atomic(out / file, plot_svg(plot));
    } else {
      BarChart chart;
      chart.title = (local ? "Local sensitivity (tornado): " : pce ? "Sobol indices (polynomial chaos): " : "Sobol indices: ") + outputs[o];
      chart.value_label = local ? outputs[o] + " change over each parameter's full range" : "index (95 % bootstrap interval)";
      std::vector<std::size_t> order(k);
      for (std::size_t i = 0; i < k; ++i) order[i] = i;
      if (local)  // tornado: largest effect on top
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
          const double ea = std::abs(r.effects[o * k + a].range_effect), eb = std::abs(r.effects[o * k + b].range_effect);
          return (std::isfinite(ea) ? ea : -1) > (std::isfinite(eb) ? eb : -1);
        });
      chart.groups = local ? std::vector<std::string>{"range effect"} : std::vector<std::string>{"first order", "total"};
      chart.values.resize(chart.groups.size());
      if (!local) chart.low.resize(2), chart.high.resize(2);
      for (std::size_t i : order) {
        const auto& e = r.effects[o * k + i];
        chart.categories.push_back(e.factor);
        if (local) {
          chart.values[0].push_back(e.range_effect);
        } else {
          chart.values[0].push_back(e.first);
          chart.values[1].push_back(e.total);
          chart.low[0].push_back(e.first_low);
          chart.high[0].push_back(e.first_high);
          chart.low[1].push_back(e.total_low);
          chart.high[1].push_back(e.total_high);
        }
      }
      write_file_atomic(out / file, bar_chart_svg(chart));
    }
    plots.push_back(file);
  }
  json report = {{"method", optimize::method_name(r.method)}, {"points", d.points.size()}, {"failed_points", r.failed_points},
                 {"samples_used", r.samples_used},              {"effects", effects}, {"plots", plots}};
  if (local) report["nominal_output"] = r.nominal_output;
  if (pce) {
    // How far to trust the indices: the surrogate's leave-one-out accuracy per output.
    json per_output = json::object();
    for (std::size_t o = 0; o < outputs.size(); ++o)
      per_output[outputs[o]] = {{"loo_q2", j(r.loo_q2[o])}, {"mean", j(r.output_mean[o])}, {"variance", j(r.output_variance[o])}};
    report["surrogate"] = {{"degree", d.settings.degree},
                           {"terms", r.terms},
                           {"bootstrap_resamples_rank_deficient", r.bootstrap_rank_deficient},
                           {"outputs", per_output}};
  }
  return report;
}

}  // namespace

int run_sensitivity(const SensitivityOptions& o, Verbosity verbosity) { return run_sensitivity_study(read_study_config(o.config), o, verbosity); }

int run_sensitivity_study(const StudyConfig& config, const SensitivityOptions& o, Verbosity verbosity) {
  check_shard_inputs(o.shard, o.jobs, o.out);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const PointStudy s = sensitivity_points(config, progress);
  prepare_out(o.out);
  const fs::path out(o.out);
  json report = evaluate_shard(s, out, o.shard, o.jobs, "sensitivity", progress, verbosity);
  report["command"] = "sensitivity";
  report["model"] = sim::joint_model_name(s.study.spec.model);
  if (optimize::parse_shard(o.shard).count == 1) report["analysis"] = analyse_and_write(out, s.design, s.outputs, shard_outputs(s, out / report["shard_file"].get<std::string>()));
  finish_report(report, progress, out / "sensitivity.json", o.json_path);
  return 0;
}

int run_sensitivity_merge(const SensitivityMergeOptions& o, Verbosity verbosity) {
  check_merge_inputs(o.shards, o.out, "sensitivity merge");
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const PointStudy s = sensitivity_points(read_study_config(o.config), progress);
  MergedPoints m = merge_points(s, o.shards, "sensitivity merge", o.out);
  m.report["analysis"] = analyse_and_write(fs::path(o.out), s.design, s.outputs, m.y);
  finish_report(m.report, progress, fs::path(o.out) / "sensitivity.json", o.json_path);
  return 0;
}

}  // namespace arthro::pipeline
