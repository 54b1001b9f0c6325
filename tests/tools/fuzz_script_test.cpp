// scripts/fuzz.sh --summary: the plateau table from the timelines a run leaves (no fuzzing, no
// clang needed), and the refusals of what it cannot summarise.
#include <gtest/gtest.h>

#include "support/run_cli.h"
#include "support/temp_dir.h"

namespace arthro::test {
namespace {

// The first line of every timeline fuzz.sh writes.
constexpr const char* kHeader = "seconds\tcov\tft\tcorpus\texecutions\tevent\n";

CliResult summary(const TempDir& dir, const std::string& targets) {
  return run_command("FUZZ_BUILD_DIR='" + dir.path().string() + "' bash '" + source_path("scripts/fuzz.sh").string() + "' --summary " + targets);
}

TEST(FuzzSummary, a_plateau_run_becomes_one_table_row) {
  TempDir dir;
  // Coverage grew at 1, 40 and 250 s, was flat for 300 s and the run was stopped at 550 s.
  write_text(dir / "timeline_recording.tsv",
             std::string(kHeader) +
             "1\t2706\t9000\t1491\t1600\tgain\n"
             "40\t2707\t9010\t1492\t50000\tgain\n"
             "250\t2710\t9050\t1500\t300000\tgain\n"
             "550\t2710\t9060\t1502\t690563\tstop:plateau:300\n");
  const CliResult r = summary(dir, "recording");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("| target | cov at start | cov at 60 / 300 / 600 s |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| recording | 2706 | 2707 / 2710 / — | 250 s (2710) | 550 s | 690563 | 1256 | **plateau** (300 s flat) |"), std::string::npos) << r.out;
}

TEST(FuzzSummary, a_run_that_hit_its_cap_or_a_finding_says_so) {
  TempDir dir;
  write_text(dir / "timeline_mesh.tsv", std::string(kHeader) + "1\t10\t20\t3\t100\tgain\n1200\t11\t21\t4\t5000\tstop:cap\n");
  write_text(dir / "timeline_table.tsv", std::string(kHeader) + "1\t5\t9\t2\t10\tgain\n34\t5\t9\t2\t900\tstop:finding\n");
  const CliResult r = summary(dir, "mesh table");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("| mesh | 10 | 10 / 10 / 10 | 1 s (10) | 1200 s | 5000 | 4 | no plateau: still growing at the cap |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| table | 5 | — / — / — | 1 s (5) | 34 s | 900 | 26 | stopped on a finding |"), std::string::npos) << r.out;
}

TEST(FuzzSummary, timelines_it_cannot_read_are_refused_naming_the_file) {
  TempDir dir;
  const CliResult missing = summary(dir, "config");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.out.find("timeline_config.tsv"), std::string::npos) << missing.out;

  write_text(dir / "timeline_study.tsv", "seconds\tcov\tft\tcorpus\texecutions\n1\t5\t9\t2\t10\n");
  const CliResult old = summary(dir, "study");
  EXPECT_EQ(old.code, 2);
  EXPECT_NE(old.out.find("timeline_study.tsv has no event column"), std::string::npos) << old.out;

  write_text(dir / "timeline_implant.tsv", std::string(kHeader) + "1\t5\t9\t2\t10\tgain\n");
  const CliResult unfinished = summary(dir, "implant");
  EXPECT_EQ(unfinished.code, 2);
  EXPECT_NE(unfinished.out.find("has no stop row"), std::string::npos) << unfinished.out;

  const CliResult unknown = summary(dir, "nosuch");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.out.find("unknown target 'nosuch'"), std::string::npos) << unknown.out;
}

}  // namespace
}  // namespace arthro::test
