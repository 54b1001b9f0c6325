#include "common/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "common/error.h"
#include "support/temp_dir.h"

namespace arthro {
namespace {

TEST(AtomicFile, writes_the_bytes) {
  test::TempDir dir;
  write_file_atomic(dir / "a.txt", std::string_view("hello"));
  EXPECT_EQ(test::read_bytes(dir / "a.txt"), "hello");
  EXPECT_EQ(dir.entries(), 1);  // no temporary left beside it
}

TEST(AtomicFile, failed_write_leaves_old_file_and_no_temporary) {
  test::TempDir dir;
  write_file_atomic(dir / "a.txt", std::string_view("old"));
  EXPECT_THROW(write_file_atomic(dir / "a.txt", [](std::ostream& out) {
                 out << "half";
                 throw ProcessError("stage failed mid-write");
               }),
               ProcessError);
  EXPECT_EQ(test::read_bytes(dir / "a.txt"), "old");
  EXPECT_EQ(dir.entries(), 1);
}

TEST(AtomicFile, missing_folder_is_input_error) {
  test::TempDir dir;
  EXPECT_THROW(write_file_atomic(dir / "no" / "such" / "a.txt", std::string_view("x")), InputError);
}

TEST(AtomicFile, stale_temporaries_of_dead_writers_are_removed_and_live_ones_kept) {
  test::TempDir dir;
  // PID 999999999 cannot be running (above pid_max); our own PID is alive.
  test::write_text(dir / ".part.stl.tmp.999999999.0", "half");
  test::write_text(dir / (".part.stl.tmp." + std::to_string(::getpid()) + ".3"), "being written");
  test::write_text(dir / "part.stl", "done");
  test::write_text(dir / ".hidden.tmp.notes", "not ours");
  EXPECT_EQ(remove_stale_temporaries(dir.path()), 1);
  EXPECT_FALSE(std::filesystem::exists(dir / ".part.stl.tmp.999999999.0"));
  EXPECT_EQ(dir.entries(), 3);
}

}  // namespace
}  // namespace arthro
