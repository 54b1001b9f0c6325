#include "support/temp_dir.h"

#include <unistd.h>

#include <atomic>
#include <fstream>

namespace arthro::test {

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() / ("arthro_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

int TempDir::entries() const {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(path_)) ++n;
  return n;
}

std::filesystem::path source_path(const std::string& relative) {
#ifdef ARTHRO_SOURCE_DIR
  return std::filesystem::path(ARTHRO_SOURCE_DIR) / relative;
#else
  return relative;
#endif
}

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

}  // namespace arthro::test
