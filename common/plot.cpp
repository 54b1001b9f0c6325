#include "common/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace arthro {

namespace {

constexpr double kWidth = 800, kHeight = 500;
constexpr double kLeft = 80, kRight = 220, kTop = 40, kBottom = 60;
const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  double map(double v) const {
    const double a = log ? std::log10(lo) : lo, b = log ? std::log10(hi) : hi;
    const double x = log ? std::log10(v) : v;
    return b > a ? (x - a) / (b - a) : 0.5;
  }
  std::vector<double> ticks() const {
    std::vector<double> t;
    if (log) {
      for (double e = std::floor(std::log10(lo)); e <= std::ceil(std::log10(hi)); ++e) {
        const double v = std::pow(10.0, e);
        if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) t.push_back(v);
      }
      return t;
    }
    const double raw = (hi - lo) / 6;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double step = raw / mag < 2 ? 2 * mag : raw / mag < 5 ? 5 * mag : 10 * mag;
    for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
    return t;
  }
};

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }

Axis fit_axis(const Plot& p, bool x) {
  Axis a;
  a.log = x ? p.log_x : p.log_y;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& s : p.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!usable(s.x[i], p.log_x) || !usable(s.y[i], p.log_y)) continue;
      const double v = x ? s.x[i] : s.y[i];
      lo = std::min(lo, v), hi = std::max(hi, v);
    }
  if (!std::isfinite(lo)) lo = a.log ? 1 : 0, hi = a.log ? 10 : 1;
  if (a.log) {
    lo = std::pow(10.0, std::floor(std::log10(lo))), hi = std::pow(10.0, std::ceil(std::log10(hi)));
    if (hi <= lo) hi = lo * 10;
  } else {
    if (hi <= lo) {
      const double d = std::max(1e-12, std::abs(lo) * 0.1);
      lo -= d, hi += d;
    }
    const double pad = 0.05 * (hi - lo);
    lo -= pad, hi += pad;
  }
  a.lo = lo, a.hi = hi;
  return a;
}

}  // namespace

std::string plot_svg(const Plot& p) {
  const Axis ax = fit_axis(p, true), ay = fit_axis(p, false);
  const double w = kWidth - kLeft - kRight, h = kHeight - kTop - kBottom;
  auto px = [&](double v) { return kLeft + ax.map(v) * w; };
  auto py = [&](double v) { return kTop + (1 - ay.map(v)) * h; };
  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(kWidth) + "\" height=\"" + num(kHeight) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += "<text x=\"" + num(kLeft + w / 2) + "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">" + escape(p.title) + "</text>\n";
  s += "<rect x=\"" + num(kLeft) + "\" y=\"" + num(kTop) + "\" width=\"" + num(w) + "\" height=\"" + num(h) + "\" fill=\"none\" stroke=\"black\"/>\n";
  for (double t : ax.ticks()) {
    const double x = px(t);
    s += "<line x1=\"" + num(x) + "\" y1=\"" + num(kTop + h) + "\" x2=\"" + num(x) + "\" y2=\"" + num(kTop) + "\" stroke=\"#ddd\"/>\n";
    s += "<text x=\"" + num(x) + "\" y=\"" + num(kTop + h + 16) + "\" text-anchor=\"middle\">" + num(t) + "</text>\n";
  }
  for (double t : ay.ticks()) {
    const double y = py(t);
    s += "<line x1=\"" + num(kLeft) + "\" y1=\"" + num(y) + "\" x2=\"" + num(kLeft + w) + "\" y2=\"" + num(y) + "\" stroke=\"#ddd\"/>\n";
    s += "<text x=\"" + num(kLeft - 6) + "\" y=\"" + num(y + 4) + "\" text-anchor=\"end\">" + num(t) + "</text>\n";
  }
  s += "<text x=\"" + num(kLeft + w / 2) + "\" y=\"" + num(kHeight - 18) + "\" text-anchor=\"middle\">" + escape(p.x_label) + "</text>\n";
  s += "<text transform=\"translate(18," + num(kTop + h / 2) + ") rotate(-90)\" text-anchor=\"middle\">" + escape(p.y_label) + "</text>\n";
  for (std::size_t k = 0; k < p.series.size(); ++k) {
    const Series& ser = p.series[k];
    const std::size_t palette = sizeof kColours / sizeof *kColours;
    const std::string colour = kColours[(ser.colour >= 0 ? static_cast<std::size_t>(ser.colour) : k) % palette];
    const std::string dash = ser.dashed ? "\" stroke-dasharray=\"6,4" : "";
    std::string points;
    std::size_t count = 0;
    for (std::size_t i = 0; i < ser.x.size() && i < ser.y.size(); ++i) {
      if (!usable(ser.x[i], p.log_x) || !usable(ser.y[i], p.log_y)) continue;
      points += num(px(ser.x[i])) + "," + num(py(ser.y[i])) + " ";
      ++count;
    }
    s += "<polyline fill=\"none\" stroke=\"" + colour + dash + "\" stroke-width=\"1.5\" points=\"" + points + "\"/>\n";
    if (count <= 50)
      for (std::size_t i = 0; i < ser.x.size() && i < ser.y.size(); ++i)
        if (usable(ser.x[i], p.log_x) && usable(ser.y[i], p.log_y))
          s += "<circle cx=\"" + num(px(ser.x[i])) + "\" cy=\"" + num(py(ser.y[i])) + "\" r=\"3\" fill=\"" + colour + "\"/>\n";
    const double ly = kTop + 10 + 18 * static_cast<double>(k);
    s += "<line x1=\"" + num(kLeft + w + 12) + "\" y1=\"" + num(ly) + "\" x2=\"" + num(kLeft + w + 36) + "\" y2=\"" + num(ly) + "\" stroke=\"" + colour + dash + "\" stroke-width=\"2\"/>\n";
    s += "<text x=\"" + num(kLeft + w + 42) + "\" y=\"" + num(ly + 4) + "\">" + escape(ser.name) + "</text>\n";
  }
  s += "</svg>\n";
  return s;
}

std::string bar_chart_svg(const BarChart& c) {
  const double bar = 24, gap = 10, left = 230, right = 40, top = 50, bottom = 50;
  const std::size_t rows = c.categories.size(), groups = std::max<std::size_t>(1, c.groups.size());
  const double row_height = bar * static_cast<double>(groups) + gap;
  const double height = top + bottom + row_height * static_cast<double>(rows);
  // Value range: always includes 0; whiskers count.
  double lo = 0, hi = 0;
  auto extend = [&](const std::vector<std::vector<double>>& v) {
    for (const auto& g : v)
      for (double x : g)
        if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  };
  extend(c.values);
  extend(c.low);
  extend(c.high);
  if (hi - lo <= 0) hi = lo + 1;
  const double plot_w = kWidth - left - right;
  auto X = [&](double v) { return left + (v - lo) / (hi - lo) * plot_w; };
  std::string out = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(kWidth) + "\" height=\"" + num(height) +
                    "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  out += "<text x=\"" + num(kWidth / 2) + "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">" + escape(c.title) + "</text>\n";
  for (std::size_t r = 0; r < rows; ++r) {
    const double y0 = top + row_height * static_cast<double>(r);
    out += "<text x=\"" + num(left - 8) + "\" y=\"" + num(y0 + row_height / 2) + "\" text-anchor=\"end\" dominant-baseline=\"middle\">" +
           escape(c.categories[r]) + "</text>\n";
    for (std::size_t g = 0; g < c.values.size(); ++g) {
      const double v = r < c.values[g].size() ? c.values[g][r] : std::nan("");
      const double y = y0 + bar * static_cast<double>(g);
      if (std::isfinite(v)) {
        const double a = X(std::min(0.0, v)), b = X(std::max(0.0, v));
        out += "<rect x=\"" + num(a) + "\" y=\"" + num(y + 2) + "\" width=\"" + num(std::max(0.5, b - a)) + "\" height=\"" + num(bar - 4) +
               "\" fill=\"" + kColours[g % 10] + "\"><title>" + escape(c.categories[r]) + ": " + num(v) + "</title></rect>\n";
      }
      if (g < c.low.size() && g < c.high.size() && r < c.low[g].size() && r < c.high[g].size() && std::isfinite(c.low[g][r]) &&
          std::isfinite(c.high[g][r])) {
        const double ym = y + bar / 2;
        out += "<path d=\"M" + num(X(c.low[g][r])) + " " + num(ym) + " H" + num(X(c.high[g][r])) + " M" + num(X(c.low[g][r])) + " " + num(ym - 5) + " V" +
               num(ym + 5) + " M" + num(X(c.high[g][r])) + " " + num(ym - 5) + " V" + num(ym + 5) + "\" stroke=\"black\" fill=\"none\"/>\n";
      }
    }
  }
  // Value axis with five ticks and the zero line.
  const double axis_y = top + row_height * static_cast<double>(rows);
  out += "<line x1=\"" + num(left) + "\" y1=\"" + num(axis_y) + "\" x2=\"" + num(left + plot_w) + "\" y2=\"" + num(axis_y) + "\" stroke=\"black\"/>\n";
  out += "<line x1=\"" + num(X(0)) + "\" y1=\"" + num(top) + "\" x2=\"" + num(X(0)) + "\" y2=\"" + num(axis_y) + "\" stroke=\"#888\"/>\n";
  for (int t = 0; t <= 4; ++t) {
    const double v = lo + (hi - lo) * t / 4;
    out += "<text x=\"" + num(X(v)) + "\" y=\"" + num(axis_y + 16) + "\" text-anchor=\"middle\">" + num(v) + "</text>\n";
  }
  out += "<text x=\"" + num(left + plot_w / 2) + "\" y=\"" + num(axis_y + 36) + "\" text-anchor=\"middle\">" + escape(c.value_label) + "</text>\n";
  for (std::size_t g = 0; g < c.groups.size(); ++g) {
    const double x = left + 150 * static_cast<double>(g);
    out += "<rect x=\"" + num(x) + "\" y=\"32\" width=\"12\" height=\"12\" fill=\"" + kColours[g % 10] + "\"/><text x=\"" + num(x + 16) +
           "\" y=\"42\">" + escape(c.groups[g]) + "</text>\n";
  }
  return out + "</svg>\n";
}

}  // namespace arthro
