#pragma once
// A study evaluated at a fixed set of points (a sensitivity design or the rows of a sweep table):
// the points shared out in shards, evaluated in parallel, each point's row kept as its own file
// so a killed study resumes, and the shards merged back. Private to pipeline/.
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/internal/study.h"

namespace arthro::pipeline::internal {

struct PointStudy {
  Study study;
  std::unique_ptr<optimize::ImplantObjective> objective;
  optimize::Design design;           ///< factors (the free parameters), points, hash
  std::vector<std::string> outputs;  ///< what each point reports, in file order
};

/// One line of a point file: label, status, the point's parameters, its outputs ("nan" for none).
std::string point_row(const std::string& label, const std::vector<double>& x, const std::vector<double>& y, const std::string& status);

/// Evaluates this shard's points in parallel. Each point's row is its own file in OUT/points,
/// written atomically as it finishes, and reused when present: a killed study resumes from them.
/// Writes OUT/shard_I_of_N.csv and returns the shard's report entries. `what` names the study
/// in messages.
nlohmann::json evaluate_shard(const PointStudy& s, const std::filesystem::path& out, const std::string& shard_text, int jobs, const std::string& what,
                              Progress& progress, Verbosity verbosity);

/// Every point's outputs from one shard file (points of other shards stay empty).
std::vector<std::vector<double>> shard_outputs(const PointStudy& s, const std::filesystem::path& shard_file);

/// A bad --shard, --jobs or --out: InputError before any work.
void check_shard_inputs(const std::string& shard_text, int jobs, const std::string& out);

/// `command` (a merge) given no shard folders, or a bad --out: InputError before any work.
void check_merge_inputs(const std::vector<std::string>& dirs, const std::string& out, const std::string& command);

struct MergedPoints {
  std::vector<std::vector<double>> y;  ///< every point's outputs
  nlohmann::json report;               ///< command, version, study hash, shard files read
};

/// Every point's outputs from the shard files in `dirs` (InputError when a point is in none, or a
/// file belongs to another study); then the output folder is made.
MergedPoints merge_points(const PointStudy& s, const std::vector<std::string>& dirs, const std::string& command, const std::string& out);

}  // namespace arthro::pipeline::internal
