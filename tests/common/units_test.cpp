#include "common/units.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace arthro {
namespace {

TEST(Units, parses_the_three_units_and_rejects_others) {
  EXPECT_EQ(parse_length_unit("mm", "--units"), LengthUnit::mm);
  EXPECT_EQ(parse_length_unit("m", "--units"), LengthUnit::m);
  EXPECT_EQ(parse_length_unit("in", "--units"), LengthUnit::in);
  try {
    parse_length_unit("cm", "--units");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cm"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("--units"), std::string::npos);
  }
}

TEST(Units, metres_per_unit) {
  EXPECT_DOUBLE_EQ(metres_per(LengthUnit::mm), 1e-3);
  EXPECT_DOUBLE_EQ(metres_per(LengthUnit::m), 1.0);
  EXPECT_DOUBLE_EQ(metres_per(LengthUnit::in), 0.0254);
}

TEST(Units, bone_extent_suggests_metres_below_two_units) {
  EXPECT_EQ(likely_unit_for_bone_extent(0.31), LengthUnit::m);
  EXPECT_EQ(likely_unit_for_bone_extent(310.0), LengthUnit::mm);
}

}  // namespace
}  // namespace arthro
