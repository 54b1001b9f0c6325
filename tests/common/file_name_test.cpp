#include "common/file_name.h"

#include <gtest/gtest.h>

namespace arthro {
namespace {

TEST(FileName, lower_extension_without_the_dot) {
  EXPECT_EQ(lower_extension("a/b/Bone.STL"), "stl");
  EXPECT_EQ(lower_extension("scan.tar.PLY"), "ply");
  EXPECT_EQ(lower_extension("README"), "");
  EXPECT_EQ(lower_extension(".hidden"), "");
}

}  // namespace
}  // namespace arthro
