#pragma once
// `arthro implant fit`, `arthro optimize`, `arthro optimize recover`, `arthro sensitivity` and
// `arthro sensitivity merge`: the implant fitted to the native bone, optimised so the implanted
// joint moves like the native one, and which parameters matter.
#include <string>
#include <vector>

#include "pipeline/display.h"
#include "pipeline/study_config.h"

namespace arthro::pipeline {

struct ImplantFitOptions {
  std::string joint, family = "distal_humerus", out, json_path;
  double region_mm = 4.0;
};
int run_implant_fit(const ImplantFitOptions& options, Verbosity verbosity);

struct OptimizeOptions {
  std::string config, out, json_path;
};
int run_optimize(const OptimizeOptions& options, Verbosity verbosity);
/// The same on a study config already read (`arthro run`'s optimisation stage); options.config
/// only names it in the outputs.
int run_optimize_study(StudyConfig config, const OptimizeOptions& options, Verbosity verbosity);

struct RecoverOptions {
  std::string truth, out, json_path;
  std::string joint = "samples/elbow/joint.yaml";
  std::string config;          ///< optional study config (optimiser, cost, free parameters)
  int max_evaluations = 0;     ///< > 0: overrides the config's
  std::vector<std::string> free;
};
int run_optimize_recover(const RecoverOptions& options, Verbosity verbosity);

struct SensitivityOptions {
  std::string config, out, json_path, shard = "1/1";
  int jobs = 0;
};
int run_sensitivity(const SensitivityOptions& options, Verbosity verbosity);
int run_sensitivity_study(const StudyConfig& config, const SensitivityOptions& options, Verbosity verbosity);

struct SensitivityMergeOptions {
  std::string config, out, json_path;
  std::vector<std::string> shards;  ///< folders written by `sensitivity --shard i/N`
};
int run_sensitivity_merge(const SensitivityMergeOptions& options, Verbosity verbosity);

/// `arthro sweep STUDY TABLE`: the study's implanted joint simulated at each row of a parameter
/// table (its columns are the parameters varied; the others keep the study's start), in
/// parallel, resumable, in shards; sweep.csv has one row per table row (name, status, the
/// parameters, every cost term and kinematic measure). Exit 1 when a row failed (the others
/// are written).
struct SweepOptions {
  std::string config, table, out, json_path, shard = "1/1";
  int jobs = 0;
};
int run_sweep(const SweepOptions& options, Verbosity verbosity);

struct SweepMergeOptions {
  std::string config, table, out, json_path;
  std::vector<std::string> shards;  ///< folders written by `sweep --shard i/N`
};
int run_sweep_merge(const SweepMergeOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
