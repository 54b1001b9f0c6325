#pragma once
// Reading stage configs from YAML and printing their defaults. Every config struct declares its
// keys once, in its visit() member; the reader, the defaults printer and the JSON writer are
// visitors over that single declaration, so file, struct and documentation cannot drift.
#include <filesystem>
#include <string>
#include <vector>

#include "mesh/scan_to_surface.h"

namespace arthro::pipeline {

/// Reads a scan-to-surface config: a YAML mapping with sections cleanup, reconstruct, repair,
/// smooth, remesh, decimate (all optional; absent keys keep their defaults). Unknown keys,
/// wrong types and out-of-range values throw InputError naming the file, line and key, with
/// the nearest valid key suggested for a misspelling. Paths in the file (decimate.roi.near_mesh)
/// are relative to the file's folder.
void load_config(const std::filesystem::path& file, mesh::ScanToSurfaceConfig& config);

/// The same from YAML text; `name` is the file name in messages and `base` the folder that
/// relative paths in it are resolved against.
void load_config_text(const std::string& text, const std::string& name, const std::filesystem::path& base, mesh::ScanToSurfaceConfig& config);

/// The config as YAML with every key, its value, unit and meaning in a comment.
std::string config_defaults_yaml(const mesh::ScanToSurfaceConfig& config);

/// The closest of `candidates` to `word` by edit distance, or "" if none is close.
std::string nearest_key(const std::string& word, const std::vector<std::string>& candidates);

/// "unknown key 'PREFIXkey' (did you mean 'PREFIXnear'?)", or with the keys valid there when
/// none is close: the message every YAML reader gives for a key it does not know.
std::string unknown_key_message(const std::string& key, const std::vector<std::string>& known, const std::string& prefix);

}  // namespace arthro::pipeline
