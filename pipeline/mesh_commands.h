#pragma once
// `arthro reconstruct` (scan -> closed surface), `arthro scan-sim` (a seeded simulated scan of a
// mesh) and `arthro metrics` (quality and distance to a reference).
#include <cstdint>
#include <string>

#include "pipeline/display.h"

namespace arthro::pipeline {

struct ReconstructOptions {
  std::string scan, out, config, json_path, units = "mm", out_units = "mm", method;
  int target_faces = -1;
  bool ascii = false;
};

struct ScanSimOptions {
  std::string mesh, out, units = "mm", out_units = "mm";
  double noise_mm = 0.05, hole_radius_mm = 1.5, outliers = 0.01;
  int points = 30000, holes = 3;
  bool no_normals = false;
  std::uint64_t seed = 1;
};

struct MetricsOptions {
  std::string mesh, reference, json_path, units = "mm", reference_units;
  int samples = 200000;
  std::uint64_t seed = 1;
};

/// Each returns 0; InputError / ProcessError as the CLI contract says.
int run_reconstruct(const ReconstructOptions& options, Verbosity verbosity);
int run_scan_sim(const ScanSimOptions& options, Verbosity verbosity);
int run_metrics(const MetricsOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
