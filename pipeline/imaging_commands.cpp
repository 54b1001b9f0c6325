#include "pipeline/imaging_commands.h"

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/csv.h"
#include "common/error.h"
#include "common/plot.h"
#include "common/version.h"
#include "imaging/camera.h"
#include "imaging/goniometer.h"
#include "imaging/markers.h"
#include "imaging/triangle.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/report.h"

namespace arthro::pipeline {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json points_json(const imaging::Markers& m) {
  json a = json::array();
  for (const auto& p : m) a.push_back({round_to(p.x(), 4), round_to(p.y(), 4)});
  return a;
}

json array3(const std::array<double, 3>& v, int digits) { return {round_to(v[0], digits), round_to(v[1], digits), round_to(v[2], digits)}; }

imaging::MarkerConfig marker_config(const LaxityOptions& o) {
  imaging::MarkerConfig c;
  if (!o.hsv.empty()) {
    // "h,s,v:h,s,v"
    double v[6];
    char sep1 = 0, sep2 = 0, sep3 = 0, sep4 = 0, sep5 = 0;
    std::istringstream in(o.hsv);
    in >> v[0] >> sep1 >> v[1] >> sep2 >> v[2] >> sep3 >> v[3] >> sep4 >> v[4] >> sep5 >> v[5];
    if (!in || sep1 != ',' || sep2 != ',' || sep3 != ':' || sep4 != ',' || sep5 != ',' || in.peek() != EOF)
      throw InputError("--hsv " + o.hsv + ": expected \"h,s,v:h,s,v\" (OpenCV scale: H 0-180, S and V 0-255)");
    for (int i = 0; i < 6; ++i)
      if (!(v[i] >= 0 && v[i] <= (i % 3 == 0 ? 180 : 255))) throw InputError("--hsv " + o.hsv + ": values out of range (H 0-180, S and V 0-255)");
    c.colour = imaging::MarkerColour::custom;
    c.hsv_lo = Eigen::Vector3d(v[0], v[1], v[2]);
    c.hsv_hi = Eigen::Vector3d(v[3], v[4], v[5]);
  } else {
    c.colour = imaging::parse_marker_colour(o.colour);
  }
  if (!(o.min_diameter_px > 0) || !(o.max_diameter_px > o.min_diameter_px))
    throw InputError("--min-diameter-px / --max-diameter-px: need 0 < min < max (got " + std::to_string(o.min_diameter_px) + ", " + std::to_string(o.max_diameter_px) + ")");
  c.min_diameter_px = o.min_diameter_px;
  c.max_diameter_px = o.max_diameter_px;
  return c;
}

struct ImageMarkers {
  imaging::Markers markers{};
  imaging::Detection detection;
  bool automatic = true;
};

std::string annotated_path(const LaxityOptions& o, const std::string& image, const std::string& label) {
  if (!o.annotate_dir.empty()) return (fs::path(o.annotate_dir) / (label + "_markers.png")).string();
  if (!o.json_path.empty() && o.json_path != "-") return (fs::path(o.json_path).parent_path() / (label + "_markers.png")).string();
  return image + ".markers.png";
}

ImageMarkers find_markers(const LaxityOptions& o, const std::string& image, const std::string& spec, const std::string& label,
                          const imaging::MarkerConfig& config, imaging::LateralSide lateral) {
  ImageMarkers m;
  if (spec != "auto") {
    m.automatic = false;
    m.markers = imaging::parse_markers(spec, "--markers (" + label + ")");
    // Still read the image: it must exist, and its size is checked against the other.
    const Eigen::Vector2i size = imaging::image_size(image);
    m.detection.width = size.x();
    m.detection.height = size.y();
    return m;
  }
  m.detection = imaging::detect_markers(image, config);
  if (m.detection.markers.size() != 3) {
    const std::string where = annotated_path(o, image, label);
    imaging::write_annotated(image, where, m.detection, {});
    throw ProcessError(image + ": found " + std::to_string(m.detection.markers.size()) + " markers, expected 3 (" +
                       std::to_string(m.detection.rejected.size()) + " more coloured blobs rejected by size or shape); see " + where +
                       " (green: accepted, red: rejected); adjust --marker-colour/--hsv/--min-diameter-px, or give --markers by hand");
  }
  std::vector<Eigen::Vector2d> pts;
  for (const auto& b : m.detection.markers) pts.push_back(b.centre_px);
  m.markers = imaging::order_markers(pts, lateral);
  return m;
}

struct PairResult {
  imaging::Laxity laxity;
  ImageMarkers before, after;
};

PairResult measure_pair(const LaxityOptions& o, const std::string& before, const std::string& after) {
  const imaging::MarkerConfig config = marker_config(o);
  if (o.lateral != "left" && o.lateral != "right") throw InputError("--lateral " + o.lateral + ": must be left or right");
  const auto lateral = o.lateral == "left" ? imaging::LateralSide::left : imaging::LateralSide::right;
  std::string spec_before = "auto", spec_after = "auto";
  if (o.markers.size() == 1 && o.markers[0] != "auto") throw InputError("--markers: give it twice, for BEFORE then AFTER (or 'auto')");
  if (o.markers.size() == 2) spec_before = o.markers[0], spec_after = o.markers[1];
  if (o.markers.size() > 2) throw InputError("--markers: at most twice (BEFORE, AFTER)");
  PairResult r;
  r.before = find_markers(o, before, spec_before, "before", config, lateral);
  r.after = find_markers(o, after, spec_after, "after", config, lateral);
  if (r.before.detection.width != r.after.detection.width || r.before.detection.height != r.after.detection.height)
    throw InputError(after, "", "is " + std::to_string(r.after.detection.width) + "x" + std::to_string(r.after.detection.height) + " but " + before + " is " +
                                    std::to_string(r.before.detection.width) + "x" + std::to_string(r.before.detection.height) + ": both photos must come from the same camera setting");
  imaging::Markers b = r.before.markers, a = r.after.markers;
  if (!o.camera.empty()) {
    const imaging::Camera cam = imaging::read_camera(o.camera);
    if (cam.width != r.before.detection.width || cam.height != r.before.detection.height)
      throw InputError(o.camera, "", "is calibrated for " + std::to_string(cam.width) + "x" + std::to_string(cam.height) + " images, these are " +
                                         std::to_string(r.before.detection.width) + "x" + std::to_string(r.before.detection.height));
    auto und = [&](const imaging::Markers& m) {
      const auto u = imaging::undistort({m[0], m[1], m[2]}, cam);
      return imaging::Markers{u[0], u[1], u[2]};
    };
    b = und(b), a = und(a);
  }
  r.laxity = imaging::laxity(b, a);
  return r;
}

json pair_json(const PairResult& r) {
  const auto& l = r.laxity;
  json j;
  j["markers_px"] = {{"before", points_json(l.before)}, {"after", points_json(l.after)}};
  j["angles_deg"] = {{"before", array3(l.before_measure.angles_deg, 4)}, {"after", array3(l.after_measure.angles_deg, 4)}};
  j["sides_px"] = {{"before", array3(l.before_measure.sides_px, 3)}, {"after", array3(l.after_measure.sides_px, 3)}};
  j["area_px2"] = {{"before", round_to(l.before_measure.area_px2, 2)}, {"after", round_to(l.after_measure.area_px2, 2)}};
  j["distortion_deg"] = array3(l.distortion_deg, 4);
  j["alpha_distortion_deg"] = round_to(l.alpha_distortion_deg, 4);
  j["area_change_percent"] = round_to(l.area_change_percent, 4);
  j["markers_source"] = {{"before", r.before.automatic ? "detected" : "given"}, {"after", r.after.automatic ? "detected" : "given"}};
  return j;
}

}  // namespace

int run_laxity(const LaxityOptions& o, Verbosity verbosity) {
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.before);
  if (!o.csv_path.empty()) check_output(o.csv_path, o.before);
  std::error_code ec;
  if (!o.annotate_dir.empty() && !fs::is_directory(o.annotate_dir, ec)) throw InputError(o.annotate_dir, "", "annotation folder does not exist");
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  json report;
  report["command"] = "laxity";
  report["arthro_version"] = kVersion;
  report["undistorted"] = !o.camera.empty();
  std::string csv = "flexion_deg,alpha_before_deg,alpha_after_deg,alpha_distortion_deg,area_change_percent,before,after\n";

  if (o.session.empty()) {
    if (o.before.empty() || o.after.empty()) throw InputError("laxity: give BEFORE and AFTER images, or --session TABLE.csv");
    auto step = progress.step("laxity");
    const PairResult r = measure_pair(o, o.before, o.after);
    const json pair = pair_json(r);
    for (const auto& [k, v] : pair.items()) report[k] = v;
    report["before"] = o.before;
    report["after"] = o.after;
    if (!o.annotate_dir.empty()) {
      imaging::write_annotated(o.before, (fs::path(o.annotate_dir) / "before_annotated.png").string(), r.before.detection,
                               {r.before.markers.begin(), r.before.markers.end()});
      imaging::write_annotated(o.after, (fs::path(o.annotate_dir) / "after_annotated.png").string(), r.after.detection,
                               {r.after.markers.begin(), r.after.markers.end()});
    }
    char line[512];
    std::snprintf(line, sizeof line, ",%.4f,%.4f,%.4f,%.4f,%s,%s\n", r.laxity.before_measure.angles_deg[1], r.laxity.after_measure.angles_deg[1],
                  r.laxity.alpha_distortion_deg, r.laxity.area_change_percent, o.before.c_str(), o.after.c_str());
    csv += line;
    if (o.json_path != "-" && verbosity != Verbosity::quiet)
      std::printf("alpha %.3f -> %.3f deg: distortion %+.3f deg; angles 1/2/3 %+.3f %+.3f %+.3f deg; area change %+.3f %%\n",
                  r.laxity.before_measure.angles_deg[1], r.laxity.after_measure.angles_deg[1], r.laxity.alpha_distortion_deg, r.laxity.distortion_deg[0],
                  r.laxity.distortion_deg[1], r.laxity.distortion_deg[2], r.laxity.area_change_percent);
  } else {
    if (!o.before.empty() || !o.after.empty()) throw InputError("laxity: give either BEFORE AFTER or --session, not both");
    const CsvTable t = read_csv(o.session);
    const int cb = t.column("before"), ca = t.column("after"), cf = t.column("flexion_deg"), cvolt = t.column("voltage_V");
    if (cb < 0 || ca < 0 || (cf < 0 && cvolt < 0)) throw InputError(o.session, "line 1", "needs columns before, after and flexion_deg (or voltage_V with --goniometer)");
    imaging::GoniometerFit fit;
    if (cf < 0) {
      if (o.goniometer.empty()) throw InputError(o.session, "line 1", "has voltage_V but no flexion_deg: give --goniometer CALIBRATION.csv");
      fit = imaging::fit_goniometer(read_csv(o.goniometer));
      report["goniometer"] = {{"slope_deg_per_V", fit.slope_deg_per_V}, {"intercept_deg", fit.intercept_deg}, {"file", o.goniometer}};
    }
    const fs::path base = fs::path(o.session).parent_path();
    auto step = progress.step("laxity session");
    json rows = json::array();
    Series alpha{"alpha distortion", {}, {}}, area{"area change / 10", {}, {}};
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
      const double flexion = cf >= 0 ? t.number(i, cf) : fit.angle(t.number(i, cvolt));
      auto resolve = [&](const std::string& p) { return fs::path(p).is_absolute() ? p : (base / p).string(); };
      const std::string b = resolve(t.rows[i][cb]), a = resolve(t.rows[i][ca]);
      PairResult r;
      try {
        r = measure_pair(o, b, a);
      } catch (const std::runtime_error& e) {
        // Name the row: which photo pair of the session failed.
        const std::string where = o.session + ":line " + std::to_string(t.lines[i]) + ": ";
        if (dynamic_cast<const InputError*>(&e)) throw InputError(where + e.what());
        throw ProcessError(where + e.what());
      }
      json row = pair_json(r);
      row["flexion_deg"] = round_to(flexion, 4);
      row["before"] = b;
      row["after"] = a;
      rows.push_back(row);
      alpha.x.push_back(flexion), alpha.y.push_back(r.laxity.alpha_distortion_deg);
      area.x.push_back(flexion), area.y.push_back(r.laxity.area_change_percent / 10);
      char line[1024];
      std::snprintf(line, sizeof line, "%.4f,%.4f,%.4f,%.4f,%.4f,%s,%s\n", flexion, r.laxity.before_measure.angles_deg[1], r.laxity.after_measure.angles_deg[1],
                    r.laxity.alpha_distortion_deg, r.laxity.area_change_percent, b.c_str(), a.c_str());
      csv += line;
      step.update(static_cast<double>(i + 1) / t.rows.size());
    }
    report["session"] = o.session;
    report["rows"] = rows;
    if (!o.json_path.empty() && o.json_path != "-") {
      Plot plot{"curve", "laxity against flexion", "flexion [deg]", "alpha distortion [deg] / area change [%/10]", false, false, {alpha, area}};
      const std::string svg = (fs::path(o.json_path).parent_path() / (fs::path(o.json_path).stem().string() + ".curve.svg")).string();
      write_file_atomic(svg, plot_svg(plot));
      report["plot"] = svg;
    }
    if (o.json_path != "-" && verbosity != Verbosity::quiet) std::fputs(csv.c_str(), stdout);
  }
  add_steps(report, progress);
  if (!o.csv_path.empty()) write_file_atomic(o.csv_path, csv);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  return 0;
}

int run_camera_calibrate(const CalibrateOptions& o, Verbosity verbosity) {
  check_output(o.out, o.images.empty() ? "" : o.images.front());
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, "");
  const imaging::BoardSpec board = imaging::parse_board(o.board);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const imaging::Calibration c = imaging::calibrate_camera(o.images, board, progress);
  imaging::write_camera(o.out, c.camera);
  json report;
  report["command"] = "camera-calibrate";
  report["arthro_version"] = kVersion;
  report["reprojection_error_px"] = round_to(c.camera.reprojection_error_px, 5);
  report["image_size_px"] = {c.camera.width, c.camera.height};
  report["focal_px"] = {round_to(c.camera.K(0, 0), 4), round_to(c.camera.K(1, 1), 4)};
  report["principal_point_px"] = {round_to(c.camera.K(0, 2), 4), round_to(c.camera.K(1, 2), 4)};
  report["distortion"] = c.camera.distortion;
  report["images_used"] = c.used;
  report["images_rejected"] = c.rejected;
  add_steps(report, progress);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  if (o.json_path != "-" && verbosity != Verbosity::quiet)
    std::printf("%s: %zu of %zu images used, reprojection error %.4f px, focal %.2f / %.2f px\n", o.out.c_str(), c.used.size(), o.images.size(),
                c.camera.reprojection_error_px, c.camera.K(0, 0), c.camera.K(1, 1));
  return 0;
}

int run_goniometer_fit(const GoniometerOptions& o, Verbosity verbosity) {
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.table);
  if (!o.out.empty()) check_output(o.out, o.convert);
  if (!o.out.empty() && o.convert.empty()) throw InputError("--out: needs --convert LOG.csv (the voltage log to convert)");
  const imaging::GoniometerFit f = imaging::fit_goniometer(read_csv(o.table));
  json report;
  report["command"] = "goniometer-fit";
  report["arthro_version"] = kVersion;
  report["slope_deg_per_V"] = round_to(f.slope_deg_per_V, 6);
  report["intercept_deg"] = round_to(f.intercept_deg, 6);
  report["rms_residual_deg"] = round_to(f.rms_residual_deg, 6);
  report["max_residual_deg"] = round_to(f.max_residual_deg, 6);
  json rows = json::array();
  for (std::size_t i = 0; i < f.voltage_V.size(); ++i)
    rows.push_back({{"voltage_V", f.voltage_V[i]}, {"angle_deg", f.angle_deg[i]}, {"fitted_deg", round_to(f.angle(f.voltage_V[i]), 6)}, {"residual_deg", round_to(f.residual_deg[i], 6)}});
  report["points"] = rows;
  if (!o.convert.empty()) {
    const CsvTable log = read_csv(o.convert);
    const int cv = log.column("voltage_V");
    if (cv < 0) throw InputError(o.convert, "line 1", "needs a voltage_V column");
    std::string out;
    for (std::size_t c = 0; c < log.header.size(); ++c) out += log.header[c] + ",";
    out += "angle_deg\n";
    for (std::size_t r = 0; r < log.rows.size(); ++r) {
      const double angle = f.angle(log.number(r, cv));
      for (const auto& field : log.rows[r]) out += field + ",";
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.4f\n", angle);
      out += buf;
    }
    report["converted_rows"] = log.rows.size();
    if (!o.out.empty()) write_file_atomic(o.out, out);
    else if (o.json_path != "-") std::fputs(out.c_str(), stdout);
  }
  if (!o.json_path.empty()) write_json(o.json_path, report);
  if (o.json_path != "-" && verbosity != Verbosity::quiet)
    std::fprintf(stderr, "angle = %.4f deg/V * voltage %+.4f deg; rms residual %.4f deg, max %.4f deg (%zu points)\n", f.slope_deg_per_V, f.intercept_deg,
                 f.rms_residual_deg, f.max_residual_deg, f.voltage_V.size());
  return 0;
}

}  // namespace arthro::pipeline
