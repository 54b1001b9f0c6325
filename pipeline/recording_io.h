#pragma once
// A recording folder (`arthro simulate --out DIR`): recording.json (the joint's metadata, one
// entry per run) and per run NAME.csv (one row per recorded frame: body poses and velocities,
// tissue lengths, tensions and lines of action, servo torque) and NAME_contacts.csv (every
// touching bone-bone contact point of those frames). Columns carry their unit in the name.
// Numbers are written in their shortest exact form, so reading gives back the same doubles.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "sim/joint_analysis.h"

namespace arthro::pipeline {

/// Writes every file atomically; `extra` is merged into recording.json (build facts, timings).
void write_recording(const std::filesystem::path& dir, const sim::JointMeta& meta, const std::vector<sim::Run>& runs, const nlohmann::json& extra);

struct LoadedRecording {
  sim::JointMeta meta;
  std::vector<sim::Run> runs;
  nlohmann::json json;  ///< recording.json as read
};

/// InputError naming the file, line and column for a missing, truncated or malformed folder.
LoadedRecording read_recording(const std::filesystem::path& dir);

}  // namespace arthro::pipeline
