#pragma once
// `arthro simulate` (joint spec -> recording folder) and `arthro analyze` (recording folder ->
// kinematics report and plots).
#include <limits>
#include <string>
#include <vector>

#include "pipeline/display.h"

namespace arthro::pipeline {

struct SimulateOptions {
  std::string spec;
  std::string protocol = "flexion-passive";
  std::string out_dir;
  std::vector<std::string> sets;  ///< dotted.key=value overrides of the spec
  std::string json_path;          ///< summary report (FILE or -)
  std::string model;              ///< "equilibrium" or "dynamic": overrides the spec's model key (empty: the spec's)
};

/// Builds the joint, runs the protocol and writes the recording folder. Returns 0.
int run_simulate(const SimulateOptions& options, Verbosity verbosity);

struct AnalyzeOptions {
  std::string dir;
  std::string json_path;   ///< FILE or -
  std::string plots_dir;   ///< default: beside the JSON file, else the recording folder
  bool no_plots = false;
  double cor_window_deg = 10.0;   ///< rotation each COR window spans
  /// Moving-average window over the poses (0: raw). NaN: by the recording's model, 0.05 s for
  /// the dynamic model's (contact makes its motion jitter), 0 for the equilibrium model's (its
  /// poses are exact: averaging would round the sweep's turning points off).
  double smoothing_s = std::numeric_limits<double>::quiet_NaN();
};

/// Analyses a recording folder; prints a summary, writes the report and SVG plots. Returns 0.
int run_analyze(const AnalyzeOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
