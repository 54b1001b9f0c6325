#pragma once
// Reading a whole input file (configs, specs, tables) with the errors every reader gives.
#include <filesystem>
#include <string>

namespace arthro {

/// The whole content of `path`. InputError "PATH: no such WHAT" when it is not a regular file,
/// "PATH: cannot read WHAT" when reading fails.
std::string read_file(const std::filesystem::path& path, const std::string& what = "file");

}  // namespace arthro
