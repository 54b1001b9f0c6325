#include "imaging/goniometer.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace arthro::imaging {
namespace {

TEST(Goniometer, exact_line_is_recovered) {
  const GoniometerFit f = fit_goniometer(parse_csv("angle_deg,voltage_V\n10,0\n30,0.2\n110,1\n", "t.csv"));
  EXPECT_NEAR(f.slope_deg_per_V, 100, 1e-9);
  EXPECT_NEAR(f.intercept_deg, 10, 1e-9);
  EXPECT_NEAR(f.rms_residual_deg, 0, 1e-9);
}

TEST(Goniometer, thesis_calibration_table_least_squares) {
  // Thesis table 6.2; its own two-point fit was A = 103.99 V + 39.31. The least-squares line
  // through all five points (computed independently: 108.0687 V + 37.1113, rms 1.397 deg).
  const GoniometerFit f = fit_goniometer(parse_csv("angle_deg,voltage_V\n60,0.226\n90,0.466\n120,0.776\n150,1.043\n180,1.324\n", "t.csv"));
  EXPECT_NEAR(f.slope_deg_per_V, 108.0687, 1e-4);
  EXPECT_NEAR(f.intercept_deg, 37.1113, 1e-4);
  EXPECT_NEAR(f.rms_residual_deg, 1.3974, 1e-4);
}

TEST(Goniometer, missing_columns_one_row_or_constant_voltage_are_input_errors) {
  EXPECT_THROW(fit_goniometer(parse_csv("angle,voltage\n1,2\n3,4\n", "t.csv")), InputError);
  EXPECT_THROW(fit_goniometer(parse_csv("angle_deg,voltage_V\n1,2\n", "t.csv")), InputError);
  EXPECT_THROW(fit_goniometer(parse_csv("angle_deg,voltage_V\n1,2\n3,2\n", "t.csv")), InputError);
}

}  // namespace
}  // namespace arthro::imaging
