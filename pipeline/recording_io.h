#pragma once
// A recording folder (`arthro simulate --out DIR`): recording.json (the joint's metadata, one
// entry per run) and per run NAME.csv (one row per recorded frame: body poses and velocities,
// tissue lengths, tensions and lines of action, servo torque) and NAME_contacts.csv (every
// touching bone-bone contact point of those frames). Columns carry their unit in the name.
// Numbers are written in their shortest exact form, so reading gives back the same doubles.
#include <filesystem>
#include <string>
#include <vector>

#include "sim/joint_analysis.h"

namespace arthro::pipeline {

/// Writes every file atomically (with facts of the build and timings beside the metadata:
/// pipeline/internal/recording_json.h).
void write_recording(const std::filesystem::path& dir, const sim::JointMeta& meta, const std::vector<sim::Run>& runs);

struct LoadedRecording {
  sim::JointMeta meta;
  std::vector<sim::Run> runs;
  /// The joint model that recorded it (recording.json's "model"; "dynamic" when absent: a
  /// recording from before the equilibrium model).
  std::string model = "dynamic";
};

/// InputError naming the file, line and column for a missing, truncated or malformed folder.
LoadedRecording read_recording(const std::filesystem::path& dir);

}  // namespace arthro::pipeline
