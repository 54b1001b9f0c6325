#pragma once
// Helpers every command shares for its report and outputs (the JSON ones:
// pipeline/internal/report_json.h).
#include <string>

namespace arthro::pipeline {

/// v rounded to `digits` decimals (reports carry no noise digits).
double round_to(double v, double digits);
/// InputError unless the output's folder exists and the output is not the input.
void check_output(const std::string& out, const std::string& in);

}  // namespace arthro::pipeline
