#pragma once
// What the CLI tests share. They live in arthro::test, next to the helpers they use: `arthro(ARGS)`
// runs the built binary, TempDir, write_text, read_bytes, source_path, and the two below.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "support/run_cli.h"
#include "support/temp_dir.h"

namespace arthro::test {

namespace fs = std::filesystem;
using Result = CliResult;

/// A JSON report a command wrote.
inline nlohmann::json read_json(const fs::path& path) { return nlohmann::json::parse(read_bytes(path)); }

/// A file of the sample elbow in the source tree, e.g. sample_file("joint.yaml").
inline std::string sample_file(const std::string& name) { return source_path("samples/elbow/" + name).string(); }

}  // namespace arthro::test
