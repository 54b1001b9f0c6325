#pragma once
// `arthro implant defaults` and `arthro implant make`: parametric implants from the command line.
#include <string>
#include <vector>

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
  double max_overhang_deg = 0;           ///< > 0: check overhangs against this limit
  std::vector<double> build_direction{0, 0, 1};  ///< the printer's up, in the implant's frame
  double min_overhang_area_mm2 = 1.0;    ///< smaller unsupported regions are reported, not failed
};
int run_implant_make(const ImplantMakeOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
