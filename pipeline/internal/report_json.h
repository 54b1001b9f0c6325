#pragma once
// The commands' JSON reports. nlohmann/json stays out of pipeline/'s public headers: only the
// commands' implementations (and tests of them) include this one.
#include <nlohmann/json.hpp>
#include <string>

#include "common/progress.h"
#include "export/printability.h"
#include "export/process_profile.h"
#include "mesh/scan_to_surface.h"

namespace arthro::pipeline {

/// Adds timings_s, peak_memory_mb, peak_memory_total_mb and warnings from the progress.
void add_steps(nlohmann::json& report, const Progress& progress);
/// Writes the report to FILE atomically, or to stdout for "-".
void write_json(const std::string& target, const nlohmann::json& report);

/// A scan-to-surface config as JSON (keys as in the YAML, values in the key's unit).
nlohmann::json config_json(mesh::ScanToSurfaceConfig config);

/// A print check's report section (DESIGN keys: closed_manifold, self_intersections, volume_mm3).
nlohmann::json check_json(const exporter::PrintCheck& check, const exporter::ProcessProfile* profile);

}  // namespace arthro::pipeline
