// The recording folder reader (`arthro analyze DIR`, the report): a small real recording read
// back, and damaged copies of it refused with an InputError naming the file and place.
#include "pipeline/recording_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "common/error.h"
#include "sim/joint_analysis.h"
#include "sim/protocol.h"
#include "support/ideal_hinge.h"
#include "support/temp_dir.h"

namespace arthro::pipeline {
namespace {

namespace fs = std::filesystem;

// A copy of tests/data/recording in `dir`, with `file`'s text `from` replaced by `to` (once; an
// empty `from` replaces the whole file).
fs::path damaged_copy(const test::TempDir& dir, const std::string& file = "", const std::string& from = "", const std::string& to = "") {
  const fs::path out = dir / "rec";
  fs::create_directories(out);
  for (const char* f : {"recording.json", "settle.csv", "settle_contacts.csv"}) {
    std::string text = test::read_bytes(test::source_path(std::string("tests/data/recording/") + f));
    if (file == f && from.empty()) {
      text = to;
    } else if (file == f) {
      const auto at = text.find(from);
      EXPECT_NE(at, std::string::npos) << from;
      if (at != std::string::npos) text.replace(at, from.size(), to);
    }
    test::write_text(out / f, text);
  }
  return out;
}

void expect_refused(const fs::path& dir, std::initializer_list<const char*> fragments) {
  try {
    read_recording(dir);
    FAIL() << "no error";
  } catch (const InputError& e) {
    for (const char* f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what() << " lacks '" << f << "'";
  }
}

TEST(RecordingReader, reads_the_small_recording_with_its_contacts) {
  test::TempDir dir;
  const LoadedRecording r = read_recording(damaged_copy(dir));
  EXPECT_EQ(r.meta.joint_name, "right elbow (Arm26 bones)");
  ASSERT_EQ(r.runs.size(), 1u);
  ASSERT_EQ(r.runs[0].recording.frames.size(), 4u);
  std::size_t contacts = 0;
  for (const auto& s : r.runs[0].recording.frames) contacts += s.body_contacts.size();
  EXPECT_EQ(contacts, 5u);
  EXPECT_EQ(r.model, "dynamic");  // written before recordings named their model
  // Written before the bulks were marked: every body reads as a bone.
  ASSERT_EQ(r.meta.bulk.size(), r.meta.bodies.size());
  for (bool b : r.meta.bulk) EXPECT_FALSE(b);
}

TEST(RecordingReader, reads_which_bodies_are_soft_tissue_bulks) {
  test::TempDir dir;
  const LoadedRecording r = read_recording(damaged_copy(dir, "recording.json", "\"name\": \"flexor_bulk\"", "\"name\": \"flexor_bulk\", \"bulk\": true"));
  ASSERT_EQ(r.meta.bodies.back(), "flexor_bulk");
  EXPECT_TRUE(r.meta.bulk.back());
  EXPECT_FALSE(r.meta.bulk.front());
  expect_refused(damaged_copy(dir, "recording.json", "\"name\": \"flexor_bulk\"", "\"name\": \"flexor_bulk\", \"bulk\": 3"), {"recording.json"});
}

TEST(RecordingReader, reads_the_model_and_refuses_one_that_is_not_a_string) {
  test::TempDir dir;
  EXPECT_EQ(read_recording(damaged_copy(dir, "recording.json", "{\n", "{\n \"model\": \"equilibrium\",\n")).model, "equilibrium");
  test::TempDir other;
  expect_refused(damaged_copy(other, "recording.json", "{\n", "{\n \"model\": 2,\n"), {"recording.json", "'model'", "expected a string"});
}

// Found by reading the reader while adding fuzz_recording: a file name that is not a string threw
// nlohmann's type_error out of the reader, and a contacts file with fewer columns was indexed past
// its rows.
TEST(RecordingReader, a_run_file_that_is_not_a_string_names_the_key) {
  test::TempDir dir;
  expect_refused(damaged_copy(dir, "recording.json", "\"settle.csv\"", "3"), {"recording.json", "'file'", "expected a string"});
}

TEST(RecordingReader, a_contacts_file_with_other_columns_names_its_header) {
  test::TempDir dir;
  expect_refused(damaged_copy(dir, "settle_contacts.csv", "", "time_s,body_a\n0.010000000000000002,ulna\n"), {"settle_contacts.csv", "line 1", "contact columns"});
}

TEST(RecordingReader, a_contact_count_that_is_no_count_names_the_line) {
  test::TempDir dir;
  expect_refused(damaged_copy(dir, "settle.csv", "\n0.005,0.03549952472458165,0,", "\n0.005,0.03549952472458165,1e300,"),
                 {"settle.csv", "line 3", "not a count"});
}

// Regression (fuzz_recording, 2026-12-13): a number beyond double range made nlohmann throw
// out_of_range (not parse_error) out of the reader.
TEST(RecordingReader, a_number_beyond_double_range_is_invalid_json_naming_the_file) {
  test::TempDir dir;
  expect_refused(damaged_copy(dir, "recording.json", "\"mass_kg\": 0.83", "\"mass_kg\": 0.965E4120150937788"), {"recording.json", "not valid JSON"});
}

TEST(RecordingReader, a_missing_run_file_is_named) {
  test::TempDir dir;
  const fs::path rec = damaged_copy(dir);
  fs::remove(rec / "settle.csv");
  expect_refused(rec, {"settle.csv"});
}

}  // namespace
}  // namespace arthro::pipeline

// Recordings of the ideal hinge written and read back.
namespace arthro::sim {
namespace {

using test::hinge_spec;

struct ShortSweep {
  Joint joint;
  std::vector<sim::Run> runs;
};
// with_chain: a flexor of four segments from the groove over the spool, so the frames carry
// its nodes.
ShortSweep short_sweep(const test::TempDir& dir, bool with_chain = false) {
  JointSpec spec = hinge_spec(dir);
  if (with_chain) {
    TissueSpec flexor;
    flexor.name = "flexor";
    flexor.kind = TissueKind::muscle;
    flexor.origin = {"groove", {0.03, 0.0, 0.0}};
    flexor.insertion = {"spool", {0.0, -0.012, 0.0}};
    flexor.stiffness_N_per_m = 100.0;
    flexor.reference_strain = -0.2;
    flexor.segments = 4;
    spec.anatomy.tissues.push_back(flexor);
  }
  spec.passive.max_flexion_rad = 20 * (M_PI / 180.0);
  Progress progress;
  ShortSweep s{build_joint(spec, progress), {}};
  s.runs = run_protocol(s.joint, Protocol::flexion_passive, progress);
  return s;
}

TEST(IdealHinge, same_spec_gives_identical_recordings) {
  test::TempDir dir;
  const ShortSweep first = short_sweep(dir), second = short_sweep(dir);
  const auto& a = first.runs;
  const auto& b = second.runs;
  const Joint& joint = first.joint;
  const JointMeta meta = joint_meta(joint, Protocol::flexion_passive);
  std::filesystem::create_directories(dir / "a");
  std::filesystem::create_directories(dir / "b");
  pipeline::write_recording(dir / "a", meta, a);
  pipeline::write_recording(dir / "b", meta, b);
  const std::string csv = test::read_bytes(dir / "a" / "flexion.csv");
  EXPECT_GT(csv.size(), 1000u);
  EXPECT_EQ(csv, test::read_bytes(dir / "b" / "flexion.csv"));
  EXPECT_EQ(test::read_bytes(dir / "a" / "recording.json"), test::read_bytes(dir / "b" / "recording.json"));
}

TEST(IdealHinge, recording_folder_round_trips_exactly) {
  test::TempDir dir;
  const ShortSweep sweep = short_sweep(dir, true);
  const Joint& joint = sweep.joint;
  const auto& runs = sweep.runs;
  std::filesystem::create_directories(dir / "rec");
  pipeline::write_recording(dir / "rec", joint_meta(joint, Protocol::flexion_passive), runs);
  const pipeline::LoadedRecording back = pipeline::read_recording(dir / "rec");
  ASSERT_EQ(back.runs.size(), 1u);
  ASSERT_EQ(back.runs[0].recording.frames.size(), runs[0].recording.frames.size());
  for (std::size_t f = 0; f < runs[0].recording.frames.size(); ++f) {
    const State& x = runs[0].recording.frames[f];
    const State& y = back.runs[0].recording.frames[f];
    ASSERT_EQ(x.time_s, y.time_s);
    for (std::size_t b = 0; b < x.bodies.size(); ++b) {
      EXPECT_EQ(x.bodies[b].X_WB.translation(), y.bodies[b].X_WB.translation());
      EXPECT_TRUE(x.bodies[b].X_WB.linear().isApprox(y.bodies[b].X_WB.linear(), 1e-15));
      EXPECT_EQ(x.bodies[b].w_W, y.bodies[b].w_W);
    }
    EXPECT_EQ(x.body_contacts.size(), y.body_contacts.size());
    // The tissues' path points (the flexor's chain nodes) come back too.
    ASSERT_EQ(x.tissues.size(), y.tissues.size());
    for (std::size_t t = 0; t < x.tissues.size(); ++t) EXPECT_EQ(x.tissues[t].p_W_nodes, y.tissues[t].p_W_nodes) << t;
  }
  std::size_t nodes = 0;
  for (const auto& t : runs[0].recording.frames.back().tissues) nodes += t.p_W_nodes.size();
  EXPECT_GT(nodes, 0u);
  EXPECT_EQ(back.meta.X_PA.matrix(), joint.X_PA.matrix());
}

}  // namespace
}  // namespace arthro::sim
