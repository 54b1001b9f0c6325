#include "common/atomic_file.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace arthro
