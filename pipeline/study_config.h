#pragma once
// The optimisation and sensitivity study config (`arthro optimize`, `arthro sensitivity`):
// which joint, which implant family and parameters, the optimiser, the cost weights and the
// sensitivity design. Format in docs/optimize.md; every key has its unit in its name.
#include <filesystem>
#include <string>
#include <vector>

#include "sim/joint.h"
#include "optimize/implant_objective.h"
#include "optimize/optimizer.h"
#include "optimize/sensitivity.h"

namespace arthro::pipeline {

struct StudyConfig {
  std::string file;                    ///< where it was read from (messages, hash)
  std::string text;                    ///< its bytes (the study hash)
  std::filesystem::path joint;         ///< native joint spec, relative paths from the config's folder
  /// The joint model every simulation of the study uses (the spec's own `model` key is
  /// overridden): equilibrium, whose poses are smooth in the implant, unless asked otherwise.
  sim::JointModel model = sim::JointModel::equilibrium;
  std::string start = "fit";           ///< fit | defaults | a parameter file
  double fit_region_mm = 4.0;          ///< bone vertices this close to the start surface are fitted
  double final_edge_mm = 0.5;          ///< the written implant's mesh resolution
  optimize::ObjectiveSettings objective;
  optimize::OptimizerSettings optimizer;
  optimize::StudySettings sensitivity;
  std::vector<std::string> factors;    ///< sensitivity factors (empty: the free parameters)
  std::string nominal;                 ///< local sensitivity point: a parameter file (empty: the start)
  std::vector<std::string> joint_sets; ///< dotted.key=value overrides of the joint spec (a pipeline's reconstructed bones)
};

/// InputError naming file, line and key: unknown keys (nearest valid one suggested), values out
/// of range, unknown family, algorithm, method or parameter.
StudyConfig read_study_config(const std::filesystem::path& file);
/// `other_sections`: top-level keys another reader takes (the pipeline config's), not rejected.
StudyConfig parse_study_config(const std::string& text, const std::string& name, const std::filesystem::path& base,
                               const std::vector<std::string>& other_sections = {});

/// The default study config as YAML, every key with its default and meaning.
std::string study_defaults_yaml();

}  // namespace arthro::pipeline
