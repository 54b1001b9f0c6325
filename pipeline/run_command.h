#pragma once
// `arthro run PIPELINE.yaml --out DIR`: the whole chain, scans to printable implant, as stages
// that each write DIR/NN-stage/ and a stage.json, cached by the content hash of what they read.
#include <string>
#include <vector>

#include "pipeline/display.h"

namespace arthro::pipeline {

struct RunOptions {
  std::string config, out, json_path;
  std::string from;   ///< rerun this stage and every later one (earlier ones from the cache)
  std::string only;   ///< rerun just this stage (the earlier ones must be cached)
  bool force = false; ///< rerun every stage
};

/// The stages in order: reconstruct, joint, native, optimize, sensitivity, export, report.
const std::vector<std::string>& stage_names();

/// Runs the stages. A failed stage's stage.json says why and the error propagates (exit 1 or 2);
/// the stages before it stay valid and the next run resumes from it.
int run_pipeline(const RunOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
