#include "common/csv.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace arthro {
namespace {

TEST(Csv, header_rows_quotes_comments_and_line_numbers) {
  const CsvTable t = parse_csv("# calibration\nangle_deg, voltage_V,note\n60,0.226,\"a, b\"\n\n90,0.466,x\n", "cal.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.column("voltage_V"), 1);
  EXPECT_EQ(t.column("nope"), -1);
  EXPECT_EQ(t.rows[0][2], "a, b");
  EXPECT_EQ(t.lines[1], 5);
  EXPECT_DOUBLE_EQ(t.number(1, 1), 0.466);
}

TEST(Csv, ragged_rows_bad_numbers_and_empty_tables_name_file_and_line) {
  try {
    parse_csv("a,b\n1,2\n3\n", "t.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.csv:line 3"), std::string::npos) << e.what();
  }
  const CsvTable t = parse_csv("a,b\n1,nan\n", "t.csv");
  try {
    t.number(0, 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2: column 'b': 'nan'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_csv("", "e.csv"), InputError);
  EXPECT_THROW(parse_csv("a,a\n", "d.csv"), InputError);
  EXPECT_THROW(parse_csv("a,\"b\n", "q.csv"), InputError);
}

}  // namespace
}  // namespace arthro
