#pragma once
// File-name helpers shared by the readers, writers and the CLI.
#include <filesystem>
#include <string>

namespace arthro {

/// Lower-cased extension without the dot ("stl", "ply"); empty when there is none.
std::string lower_extension(const std::filesystem::path& path);

}  // namespace arthro
