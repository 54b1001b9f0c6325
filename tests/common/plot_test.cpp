#include "common/plot.h"

#include <gtest/gtest.h>

#include <cmath>

namespace arthro {
namespace {

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(PlotSvg, one_polyline_per_series_with_escaped_legend) {
  Plot p{"x", "a <title>", "t [s]", "y & z", false, false, {{"first", {0, 1, 2}, {0, 1, 4}}, {"second", {0, 1}, {1, 0}}}};
  const std::string svg = plot_svg(p);
  EXPECT_EQ(count(svg, "<polyline"), 2);
  EXPECT_NE(svg.find("a &lt;title&gt;"), std::string::npos);
  EXPECT_NE(svg.find("y &amp; z"), std::string::npos);
  EXPECT_EQ(svg, plot_svg(p));  // deterministic
}

TEST(PlotSvg, log_axes_leave_out_non_positive_and_non_finite_points) {
  Plot p{"c", "c", "n", "err", true, true, {{"s", {5, 10, 0, 20, 40}, {1e-2, 1e-3, 1.0, NAN, 1e-4}}}};
  const std::string svg = plot_svg(p);
  EXPECT_EQ(count(svg, "<circle"), 3);  // (0, 1) is off the log axis, (20, NaN) is not a point
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
}

}  // namespace
}  // namespace arthro
