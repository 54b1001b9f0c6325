#pragma once
// `arthro implant fit`, `arthro optimize` and `arthro optimize recover`: the implant fitted to the
// native bone, and optimised so the implanted joint moves like the native one.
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
  int jobs = 0;  ///< a gradient's evaluations in parallel (gradient-based methods; 0: one per core)
};
int run_optimize(const OptimizeOptions& options, Verbosity verbosity);
/// The same on a study config already read (`arthro run`'s optimisation stage); options.config
/// only names it in the outputs.
int run_optimize_study(StudyConfig config, const OptimizeOptions& options, Verbosity verbosity);

struct RecoverOptions {
  std::string truth, out, json_path;
  std::string joint;           ///< empty: the config's joint (needed without a config)
  std::string config;          ///< optional study config (optimiser, cost, free parameters)
  int max_evaluations = 0;     ///< > 0: overrides the config's
  std::vector<std::string> free;
  int jobs = 0;                ///< as OptimizeOptions::jobs
};
int run_optimize_recover(const RecoverOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
