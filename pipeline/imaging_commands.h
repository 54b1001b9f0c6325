#pragma once
// `arthro laxity`, `arthro camera-calibrate`, `arthro goniometer-fit`: the image-based laxity
// measurement (imaging/) from the command line.
#include <string>
#include <vector>

#include "pipeline/display.h"

namespace arthro::pipeline {

struct LaxityOptions {
  std::string before, after, session, goniometer;
  std::vector<std::string> markers;  ///< "auto", or manual points for BEFORE then AFTER
  std::string colour = "green", hsv, lateral = "left", camera, annotate_dir, json_path, csv_path;
  double min_diameter_px = 6, max_diameter_px = 600;
};
int run_laxity(const LaxityOptions& options, Verbosity verbosity);

struct CalibrateOptions {
  std::vector<std::string> images;
  std::string board, out, json_path;
};
int run_camera_calibrate(const CalibrateOptions& options, Verbosity verbosity);

struct GoniometerOptions {
  std::string table, convert, out, json_path;
};
int run_goniometer_fit(const GoniometerOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
