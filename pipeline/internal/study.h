#pragma once
// What `implant fit`, `optimize`, `optimize recover`, `sensitivity` and `sweep` share: the study
// prepared from its config (joint, implant family placed on the proximal bone, start values, the
// native joint measured), and the small writers their reports use. Private to pipeline/.
#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/progress.h"
#include "optimize/fit.h"
#include "pipeline/display.h"
#include "pipeline/study_config.h"
#include "sim/joint.h"

namespace arthro::pipeline::internal {

constexpr double kDeg = M_PI / 180.0;

/// The terms every evaluation reports, in the order history and study files list them.
extern const std::vector<std::string> kTerms;

void say(Verbosity verbosity, const std::string& text);

/// A number as history and point files write it ("nan" too); InputError naming `where` otherwise.
double parse_exact(const std::string& text, const std::string& where);

/// The family frame on the joint's proximal bone: origin at the joint centre, x lateral (from the
/// epicondyles), y proximal (towards the humeral head), z anterior; mirrored for a right arm.
mesh::implant::Placement placement_for(const sim::JointSpec& spec, const mesh::implant::Family& family);

const sim::BoneSpec& bone_named(const sim::JointSpec& spec, const std::string& name);

/// What a cache key takes of a bone's files: its name, its mesh's SHA-256 and, when it has a
/// fitted articular surface, that parameter file's.
std::string bone_files_key(const sim::BoneSpec& bone);

/// Bone vertices within `region_m` of the start surface and inside its axial extent.
std::vector<Eigen::Vector3d> articular_points(const TriMesh& bone, const mesh::implant::Family& family, const std::vector<double>& start,
                                              const mesh::implant::Placement& placement, double region_m);

std::string parameters_yaml(const mesh::implant::Family& family, const std::vector<double>& values, const std::string& comment);
nlohmann::json parameters_json(const mesh::implant::Family& family, const std::vector<double>& values);
nlohmann::json measure_json(const optimize::JointMeasure& m);

/// What `optimize`, `sensitivity` and `sweep` start from.
struct Study {
  StudyConfig config;
  sim::JointSpec spec;
  const mesh::implant::Family* family = nullptr;
  mesh::implant::Placement placement;
  std::vector<double> start;
  optimize::FitResult fit;
  bool fitted = false;
  optimize::JointMeasure native;
  std::string hash;  ///< config, joint spec and bone mesh bytes, arthro version
};

/// Reads the joint, places the family, finds the start values (fit, defaults or a file) and
/// measures the native joint.
Study prepare(const StudyConfig& config, Progress& progress);

/// Inputs are read and checked before the output folder is made: bad input leaves nothing.
void check_out(const std::string& out);
/// check_out, then the folder made (and temporaries of a killed run removed).
void prepare_out(const std::string& out);

/// add_steps, then the report written to `file` and, when given, to `json_path`.
void finish_report(nlohmann::json& report, const Progress& progress, const std::filesystem::path& file, const std::string& json_path);

}  // namespace arthro::pipeline::internal
