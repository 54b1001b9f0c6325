// The bad-input corpus (tests/data/bad/cases.csv): every failure class through the command that
// reads it — exit 2, a message naming the file and the place, and no output left behind.
#include <gtest/gtest.h>

#include <set>

#include "common/csv.h"
#include "support/run_cli.h"
#include "support/temp_dir.h"

namespace arthro {
namespace {

namespace fs = std::filesystem;

std::string replaced(std::string s, const std::string& key, const std::string& value) {
  for (std::size_t p; (p = s.find(key)) != std::string::npos;) s.replace(p, key.size(), value);
  return s;
}

TEST(BadInputCorpus, every_file_exits_2_naming_file_and_place_with_no_output) {
  const fs::path bad = test::source_path("tests/data/bad");
  const CsvTable cases = read_csv(bad / "cases.csv");
  ASSERT_GE(cases.rows.size(), 15u);
  const int file = cases.column("file"), command = cases.column("command"), place = cases.column("place"), kind = cases.column("class");
  std::set<std::string> classes;
  for (const auto& row : cases.rows) {
    test::TempDir dir;
    const std::string out = (dir / "out").string();
    std::string cmd = replaced(row[static_cast<std::size_t>(command)], "{in}", (bad / row[static_cast<std::size_t>(file)]).string());
    cmd = replaced(replaced(cmd, "{out}", out), "{joint}", test::source_path("samples/elbow/joint.yaml").string());
    // Relative paths in a command (sample scans) are from the repository.
    const test::CliResult r = test::run_command("cd " + test::source_path("").string() + " && " + ARTHRO_BINARY + " " + cmd);
    SCOPED_TRACE(cmd);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(row[static_cast<std::size_t>(file)]), std::string::npos) << "message does not name the file: " << r.out;
    EXPECT_NE(r.out.find(row[static_cast<std::size_t>(place)]), std::string::npos) << "message does not name the place: " << r.out;
    for (const char* suffix : {"", ".stl"}) EXPECT_FALSE(fs::exists(out + suffix)) << out << suffix;
    classes.insert(row[static_cast<std::size_t>(kind)]);
  }
  for (const char* c : {"empty", "truncated", "lying header", "nan", "inf", "huge coordinates", "huge count", "wrong units", "non-manifold",
                        "binary junk", "unknown key", "wrong type", "out of range"})
    EXPECT_TRUE(classes.count(c)) << "no case of class " << c;
}

}  // namespace
}  // namespace arthro
