#pragma once
// Helpers every command shares for its report and outputs.
#include <nlohmann/json.hpp>
#include <string>

#include "common/progress.h"

namespace arthro::pipeline {

/// v rounded to `digits` decimals (reports carry no noise digits).
double round_to(double v, double digits);
/// Adds timings_s, peak_memory_mb, peak_memory_total_mb and warnings from the progress.
void add_steps(nlohmann::json& report, const Progress& progress);
/// Writes the report to FILE atomically, or to stdout for "-".
void write_json(const std::string& target, const nlohmann::json& report);
/// InputError unless the output's folder exists and the output is not the input.
void check_output(const std::string& out, const std::string& in);

}  // namespace arthro::pipeline
