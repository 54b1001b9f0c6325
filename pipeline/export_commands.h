#pragma once
// `arthro repair` and `arthro export batch`: printable parts from the command line (export/).
#include <optional>
#include <string>

#include "export/printability.h"
#include "export/process_profile.h"
#include "pipeline/display.h"

namespace arthro::pipeline {

/// Process profile selection with optional overrides of its limits.
struct ProfileOptions {
  std::string name;  ///< "" for no profile check
  double min_wall_mm = 0, min_feature_mm = 0, layer_mm = 0;  ///< 0: the profile's value
};

/// The profile the options ask for (nullopt without --profile); InputError for overrides
/// without a profile or limits that make no sense.
std::optional<exporter::ProcessProfile> resolve_profile(const ProfileOptions& options);

/// The profile violations, one per line ("  wall: 0.62 mm < 0.80 mm over 40 faces at (x, y, z) mm").
std::string violations_text(const exporter::PrintCheck& check);

struct RepairOptions {
  std::string in, out, json_path, units = "mm", out_units = "mm";
  bool ascii = false;
  double merge_tolerance_mm = 1e-3;
  double min_component_fraction = 0.01;
  double shape_tolerance = 0.01;
  bool no_fill_holes = false;
  bool keep_self_intersections = false;
  bool no_union = false;
  bool keep_debris = false;
  ProfileOptions profile;
};
int run_repair(const RepairOptions& options, Verbosity verbosity);

struct BatchOptions {
  std::string table, out, family = "distal_humerus", format = "stl", json_path;
  int jobs = 0;  ///< 0: one per core
  double edge_mm = 0.5;
  ProfileOptions profile;
};
/// One printable part per row of a parameter table, resumable, with a manifest (CSV and JSON).
/// Table errors (unknown column, not a number, out of bounds, a row the family rejects) are
/// InputErrors before anything is written; rows that fail later are reported in the manifest
/// and make the command exit 1 after the others are done.
int run_export_batch(const BatchOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
