#include "pipeline/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "pipeline/internal/report_json.h"

namespace arthro::pipeline {

double round_to(double v, double digits) {
  const double scale = std::pow(10.0, digits);
  return std::round(v * scale) / scale;
}

void add_steps(nlohmann::json& report, const Progress& progress) {
  nlohmann::json timings = nlohmann::json::object(), memory = nlohmann::json::object();
  for (const auto& s : progress.steps()) {
    timings[s.name] = round_to(timings.value(s.name, 0.0) + s.seconds, 4);
    memory[s.name] = std::max(memory.value(s.name, 0.0), round_to(s.peak_memory_mb, 1));
  }
  report["timings_s"] = timings;
  report["peak_memory_mb"] = memory;
  // Each step resets the kernel's peak-RSS mark, so the run's peak is the largest step's.
  double peak = 0;
  for (const auto& [name, mb] : memory.items()) peak = std::max(peak, mb.get<double>());
  report["peak_memory_total_mb"] = peak;
  report["warnings"] = progress.warnings();
}

void write_json(const std::string& target, const nlohmann::json& report) {
  const std::string text = report.dump(2) + "\n";
  if (target == "-") std::fwrite(text.data(), 1, text.size(), stdout);
  else write_file_atomic(target, text);
}

void check_output(const std::string& out, const std::string& in) {
  std::error_code ec;
  const auto parent = std::filesystem::path(out).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec)) throw InputError(out, "", "output folder does not exist");
  if (!in.empty() && std::filesystem::exists(in, ec) && std::filesystem::exists(out, ec) && std::filesystem::equivalent(in, out, ec))
    throw InputError(out, "", "output would overwrite the input");
}

}  // namespace arthro::pipeline
