#pragma once
// Writing outputs so a failed or killed run never leaves a half file (DESIGN.md).
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string_view>

namespace arthro {

/// Writes `path` by calling `write` on a temporary file in the same folder, flushing it to disk
/// and renaming it over `path`. If `write` throws, the temporary file is removed and `path` is
/// untouched. Throws InputError when the folder cannot be written.
void write_file_atomic(const std::filesystem::path& path,
                       const std::function<void(std::ostream&)>& write);

/// Convenience: writes `bytes` atomically.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

/// Removes the temporary files write_file_atomic left in `folder` when a process writing them
/// was killed (`.NAME.tmp.PID.N` whose PID is no longer running); returns how many. A resumed
/// run calls it on its output folders.
int remove_stale_temporaries(const std::filesystem::path& folder);

}  // namespace arthro
