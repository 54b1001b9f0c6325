#pragma once
// Line plots written as SVG: the figures reports put beside their JSON (validation scenes,
// kinematics, sensitivity). Plain data in, a self-contained SVG document out.
#include <string>
#include <vector>

namespace arthro {

struct Series {
  std::string name;
  std::vector<double> x, y;
  bool dashed = false;  ///< e.g. the analytic curve beside the simulated one
  int colour = -1;      ///< palette index; -1: the series' position
};

struct Plot {
  std::string name;  ///< file-name part, e.g. "position"
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  std::vector<Series> series;
};

/// The plot as an SVG document (800 x 500 px): axes with ticks, one coloured polyline per
/// series (with markers when it has few points), a legend. Non-finite points, and
/// non-positive ones on a log axis, are left out. Deterministic text for the same plot.
std::string plot_svg(const Plot& plot);

/// Horizontal bars, one row per category, one bar per group in each row (e.g. Sobol first-order
/// and total indices), with optional interval whiskers: tornado charts and index bars.
struct BarChart {
  std::string title, value_label;
  std::vector<std::string> categories;           ///< row labels, top to bottom
  std::vector<std::string> groups;               ///< one legend entry per bar of a row
  std::vector<std::vector<double>> values;       ///< [group][category]
  std::vector<std::vector<double>> low, high;    ///< optional whiskers, same shape (empty: none)
};

/// The chart as SVG (800 px wide, 24 px per bar); non-finite values are drawn as no bar.
/// Deterministic text for the same chart.
std::string bar_chart_svg(const BarChart& chart);

}  // namespace arthro
