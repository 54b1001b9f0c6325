// The architecture's rule on headers (docs/architecture.md): a module's public headers (its
// folder's own .h files, not internal/) include none of the heavy libraries — CGAL, Bullet,
// OpenCV, nlohmann/json — so what includes them does not compile them, and a library's types do
// not leak into another module's interface.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "support/temp_dir.h"

namespace arthro {
namespace {

TEST(PublicHeaders, include_no_cgal_bullet_opencv_or_json) {
  const std::regex heavy(R"(^\s*#\s*include\s*[<"](CGAL/|btBullet|Bullet|LinearMath/|opencv2/|nlohmann/))");
  int headers = 0;
  for (const char* module : {"common", "mesh", "mesh/implant", "sim", "optimize", "export", "imaging", "pipeline"}) {
    for (const auto& entry : std::filesystem::directory_iterator(test::source_path(module))) {
      if (entry.path().extension() != ".h") continue;
      ++headers;
      std::ifstream in(entry.path());
      std::string line;
      for (int n = 1; std::getline(in, line); ++n)
        EXPECT_FALSE(std::regex_search(line, heavy)) << entry.path().string() << ":" << n << ": " << line;
    }
  }
  EXPECT_GT(headers, 50);  // the folders were found
}

}  // namespace
}  // namespace arthro
