#pragma once
// The pipeline config `arthro run` reads: the study sections of `arthro optimize` (joint,
// implant, optimize, cost, sensitivity) plus the scans to rebuild the bones from, which optional
// stages run, the printable export and the report. Format in docs/pipeline.md; every key has its
// unit in its name.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "pipeline/export_commands.h"
#include "pipeline/study_config.h"

namespace arthro::pipeline {

/// One bone rebuilt from a scan; its mesh replaces the joint spec's.
struct ScanInput {
  std::string bone;
  std::filesystem::path scan;
  std::string units = "mm";
  std::filesystem::path reference;  ///< optional true surface: the scan-to-mesh accuracy
  int target_faces = -1;            ///< -1: the reconstruct config's
};

struct PipelineConfig {
  std::string file;
  StudyConfig study;
  std::filesystem::path reconstruct_config;  ///< empty: the defaults (`arthro config defaults`)
  std::vector<ScanInput> scans;
  /// The scans are another patient's: the joint spec is adapted onto the reconstructed bones
  /// (arthro joint adapt) instead of having its meshes replaced under the spec's landmarks.
  bool adapt = false;
  bool sensitivity = false;                  ///< run the sensitivity stage
  /// The native stage also simulates the native joint with the other joint model, and the
  /// report shows the two models' numbers side by side.
  bool both_models = false;
  ProfileOptions profile{"ebm_ti6al4v"};     ///< the printable export's process check
  std::vector<std::string> formats{"stl", "3mf"};
  int playback_frames = 90;                  ///< frames of each motion in the report's 3D view
  /// Each top-level section as canonical YAML text ("~" when absent): what a stage's cache key
  /// covers of the config.
  std::map<std::string, std::string> sections;
};

/// InputError naming file, line and key for unknown keys (nearest valid one suggested), wrong
/// types, values out of range, an unknown profile or format, a bone scanned twice.
PipelineConfig read_pipeline_config(const std::filesystem::path& file);
PipelineConfig parse_pipeline_config(const std::string& text, const std::string& name, const std::filesystem::path& base);

/// The pipeline sections' defaults as YAML with each key's meaning (the study's sections are
/// printed by study_defaults_yaml).
std::string pipeline_defaults_yaml();

}  // namespace arthro::pipeline
