#pragma once
// `arthro sensitivity` and `arthro sensitivity merge`: which implant parameters matter — local
// elasticities at the optimum, Morris screening or Sobol indices of the implanted joint's outputs.
#include <string>
#include <vector>

#include "pipeline/display.h"
#include "pipeline/study_config.h"

namespace arthro::pipeline {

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

}  // namespace arthro::pipeline
