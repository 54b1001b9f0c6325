#pragma once
// Reading a whole input file (configs, specs, tables) with the errors every reader gives.
#include <cstdint>
#include <filesystem>
#include <string>

namespace arthro {

/// The most bytes arthro reads from one input file, or decodes from one compressed block of
/// one: 4 GiB unless the CLI's --max-input-mb sets it (process-wide, set once at start).
/// Inputs over it are refused before anything is allocated for them.
std::uint64_t input_limit_bytes();
void set_input_limit_bytes(std::uint64_t bytes);

/// InputError "FILE: WHAT is N bytes, over the input limit of L bytes (--max-input-mb)".
void check_input_bytes(std::uint64_t bytes, const std::string& file, const std::string& what);

/// The whole content of `path`. InputError "PATH: no such WHAT" when it is not a regular file,
/// "PATH: cannot read WHAT" when reading fails, and when it is over the input limit.
std::string read_file(const std::filesystem::path& path, const std::string& what = "file");

}  // namespace arthro
