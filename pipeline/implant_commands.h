#pragma once
// `arthro implant defaults` and `arthro implant make`: parametric implants from the command line.
#include <string>

#include "pipeline/display.h"
#include "pipeline/export_commands.h"

namespace arthro::pipeline {

struct ImplantDefaultsOptions {
  std::string family = "distal_humerus";
};
int run_implant_defaults(const ImplantDefaultsOptions& options);

struct ImplantMakeOptions {
  std::string params, out, json_path, out_units = "mm";
  bool ascii = false;
  double edge_mm = 0.5;
  ProfileOptions profile;
};
int run_implant_make(const ImplantMakeOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
