#pragma once
// `arthro validate`: the engine validation scenes (sim/validation.h) from the command line.
#include <string>
#include <vector>

#include "pipeline/display.h"

namespace arthro::pipeline {

struct ValidateOptions {
  std::string scene = "all";
  std::vector<std::string> sets;  ///< "key=value" or "key=v1,v2,..."
  std::string json_path;          ///< FILE or "-"
  std::string plots_dir;          ///< default: beside the JSON file
  bool list_keys = false;
};

/// Runs the scenes, prints the table on stdout (unless the JSON goes there), writes the JSON
/// and SVG plots. Returns 0 when every metric passes, 1 otherwise.
int run_validate(const ValidateOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
