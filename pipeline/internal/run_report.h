#pragma once
// `arthro run`'s report stage: report.json (every number the report shows), report.html (one
// self-contained page: tables, plotly charts and a 3D view that plays back the native and the
// implanted motion) and the figures as SVG.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/run_config.h"

namespace arthro::pipeline {

struct RunReportInputs {
  const PipelineConfig& config;
  std::filesystem::path config_file;
  std::filesystem::path out;      ///< the run's folder: report.json and report.html go here
  std::filesystem::path dir;      ///< the report stage's folder: figures and the implanted analysis
  const nlohmann::json& stages;   ///< stage name -> its stage.json (the stages before the report)
  const std::vector<std::string>& joint_sets;  ///< the joint spec's reconstructed-bone overrides
};

/// Reads the stages' outputs and writes the report; returns the files written (stage.json's
/// "outputs"). ProcessError when an earlier stage's output is missing.
nlohmann::json write_run_report(const RunReportInputs& in);

/// The numbers of report.json as a page: `view` (meshes, motions, curves) is embedded beside
/// them. Deterministic: the same inputs give the same bytes.
std::string report_html(const nlohmann::json& report, const nlohmann::json& view);

}  // namespace arthro::pipeline
