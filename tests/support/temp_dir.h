#pragma once
// A fresh folder per test, removed afterwards, and paths into the repository.
#include <filesystem>
#include <string>

namespace arthro::test {

class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  /// Number of entries in the folder (to check that a failed command wrote nothing).
  int entries() const;

 private:
  std::filesystem::path path_;
};

/// A file of the repository, e.g. source_path("samples/elbow/scans/humerus_scan.xyz").
std::filesystem::path source_path(const std::string& relative);

/// The whole content of a file ("" when it cannot be read).
std::string read_bytes(const std::filesystem::path& path);

/// Writes `text` to `path` (test fixtures).
void write_text(const std::filesystem::path& path, const std::string& text);

}  // namespace arthro::test
