#pragma once
// A recording folder written with the commands' facts (build, timings, model) merged into
// recording.json: the JSON side of pipeline/recording_io.h.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "sim/joint_analysis.h"

namespace arthro::pipeline {

/// write_recording with `extra` merged into recording.json.
void write_recording(const std::filesystem::path& dir, const sim::JointMeta& meta, const std::vector<sim::Run>& runs, const nlohmann::json& extra);

}  // namespace arthro::pipeline
