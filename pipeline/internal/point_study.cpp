#include "pipeline/internal/point_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include "common/atomic_file.h"
#include "common/csv.h"
#include "common/error.h"
#include "common/number_text.h"
#include "common/parallel.h"
#include "common/read_file.h"
#include "common/version.h"
#include "pipeline/report.h"

namespace arthro::pipeline::internal {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<double> output_values(const optimize::Evaluation& e, const std::vector<std::string>& names) {
  std::vector<double> y;
  for (const std::string& n : names) {
    if (!e.ok) {
      y.push_back(std::numeric_limits<double>::quiet_NaN());
    } else if (n == "rom_deg") {
      y.push_back(e.terms.at("flexion_deg") - e.terms.at("extension_deg"));
    } else {
      y.push_back(e.terms.at(n));
    }
  }
  return y;
}

std::string points_header(const optimize::Design& d, const std::vector<std::string>& outputs) {
  std::string h = "# study " + d.hash + "\npoint,status";
  for (const auto& f : d.factors) h += "," + f.name;
  for (const auto& o : outputs) h += "," + o;
  return h + "\n";
}

// Reads a shard file's rows into `y` (by point index); returns how many rows it held.
int read_points(const fs::path& file, const optimize::Design& d, const std::vector<std::string>& outputs, std::vector<std::vector<double>>& y,
                std::vector<char>& have) {
  const std::string text = read_file(file, "shard file");
  const auto nl = text.find('\n');
  if (text.substr(0, nl) != "# study " + d.hash)
    throw InputError(file.string(), "line 1", "belongs to another study (config, joint, bone or design differ)");
  const CsvTable t = parse_csv(text.substr(nl + 1), file.string());
  const std::size_t k = d.factors.size();
  int rows = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const std::string where = file.string() + ":line " + std::to_string(t.lines[r] + 1);
    if (row.size() != 2 + k + outputs.size()) throw InputError(where + ": expected " + std::to_string(2 + k + outputs.size()) + " fields");
    const double index = parse_exact(row[0], where);
    if (!(index >= 0 && index < static_cast<double>(d.points.size())) || index != std::floor(index)) throw InputError(where + ": no point " + row[0]);
    const auto i = static_cast<std::size_t>(index);
    std::vector<double> v;
    for (std::size_t j = 0; j < outputs.size(); ++j) v.push_back(parse_exact(row[2 + k + j], where));
    y[i] = v;
    have[i] = 1;
    ++rows;
  }
  return rows;
}

// Every point's outputs from the shard files in `dirs`; InputError when one is missing.
std::vector<std::vector<double>> merge_shards(const PointStudy& s, const std::vector<std::string>& dirs, const std::string& command, int* files_read) {
  std::vector<std::vector<double>> y(s.design.points.size());
  std::vector<char> have(s.design.points.size(), 0);
  int files = 0;
  for (const std::string& dir : dirs) {
    if (!fs::is_directory(dir)) throw InputError(command + ": '" + dir + "' is not a folder");
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("shard_", 0) == 0 && entry.path().extension() == ".csv") {
        read_points(entry.path(), s.design, s.outputs, y, have);
        ++files;
      }
    }
  }
  const auto missing = std::count(have.begin(), have.end(), 0);
  if (missing > 0)
    throw InputError(command + ": " + std::to_string(missing) + " of " + std::to_string(have.size()) + " points are in none of the " +
                     std::to_string(files) + " shard files (run the missing shards first)");
  if (files_read) *files_read = files;
  return y;
}

}  // namespace

std::string point_row(const std::string& label, const std::vector<double>& x, const std::vector<double>& y, const std::string& status) {
  std::string r = label + "," + status;
  for (double v : x) r += "," + number_text(v);
  for (double v : y) r += "," + (std::isfinite(v) ? number_text(v) : std::string("nan"));
  return r + "\n";
}

json evaluate_shard(const PointStudy& s, const fs::path& out, const std::string& shard_text, int jobs, const std::string& what, Progress& progress,
                    Verbosity verbosity) {
  const optimize::Shard shard = optimize::parse_shard(shard_text);
  const std::vector<std::size_t> mine = optimize::shard_points(s.design.points.size(), shard);
  const fs::path points_dir = out / "points";
  fs::create_directories(points_dir);
  remove_stale_temporaries(points_dir);
  const std::string header = points_header(s.design, s.outputs);
  std::vector<std::string> rows(mine.size());
  std::vector<char> done(mine.size(), 0);
  int reused = 0;
  for (std::size_t m = 0; m < mine.size(); ++m) {
    const fs::path f = points_dir / (std::to_string(mine[m]) + ".csv");
    if (!fs::exists(f)) continue;
    const std::string text = read_file(f, what + " point");
    if (text.rfind(header, 0) != 0) continue;
    rows[m] = text.substr(header.size());
    done[m] = 1;
    ++reused;
  }
  if (reused) say(verbosity, "resuming: " + std::to_string(reused) + " of " + std::to_string(mine.size()) + " points already evaluated");
  const auto t0 = std::chrono::steady_clock::now();
  std::mutex m_progress;
  int failed = 0;
  {
    auto step = progress.step("evaluate " + std::to_string(mine.size()) + " points");
    parallel_tasks(
        mine.size(),
        [&](std::size_t m) {
          if (done[m]) return;
          const std::size_t i = mine[m];
          const std::vector<double>& x = s.design.points[i];
          optimize::Evaluation e;
          try {
            e = (*s.objective)(x);
          } catch (const std::exception& ex) {
            e.ok = false;
            e.error = ex.what();
          }
          rows[m] = point_row(std::to_string(i), x, output_values(e, s.outputs), e.ok ? "ok" : "failed");
          write_file_atomic(points_dir / (std::to_string(i) + ".csv"), header + rows[m]);
          if (!e.ok) {
            std::lock_guard<std::mutex> lock(m_progress);
            ++failed;
            progress.warn("point " + std::to_string(i) + " failed: " + e.error);
          }
        },
        static_cast<unsigned>(jobs));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string text = header;
  for (const auto& r : rows) text += r;
  const std::string shard_name = "shard_" + std::to_string(shard.index) + "_of_" + std::to_string(shard.count) + ".csv";
  write_file_atomic(out / shard_name, text);
  return {{"arthro_version", kVersion},   {"study_hash", s.design.hash},   {"shard", shard_text},
          {"points_in_shard", mine.size()}, {"points_reused", reused},      {"points_failed", failed},
          {"evaluate_time_s", round_to(seconds, 3)}, {"shard_file", shard_name}};
}

std::vector<std::vector<double>> shard_outputs(const PointStudy& s, const fs::path& shard_file) {
  std::vector<std::vector<double>> y(s.design.points.size());
  std::vector<char> have(s.design.points.size(), 0);
  read_points(shard_file, s.design, s.outputs, y, have);
  return y;
}

void check_shard_inputs(const std::string& shard_text, int jobs, const std::string& out) {
  optimize::parse_shard(shard_text);
  if (jobs < 0) throw InputError("--jobs must be >= 0 (0: all cores), got " + std::to_string(jobs));
  check_out(out);
}

void check_merge_inputs(const std::vector<std::string>& dirs, const std::string& out, const std::string& command) {
  if (dirs.empty()) throw InputError(command + ": give the shard folders to merge");
  check_out(out);
}

MergedPoints merge_points(const PointStudy& s, const std::vector<std::string>& dirs, const std::string& command, const std::string& out) {
  MergedPoints m;
  int files = 0;
  m.y = merge_shards(s, dirs, command, &files);
  prepare_out(out);
  m.report = {{"command", command}, {"arthro_version", kVersion}, {"study_hash", s.design.hash}, {"shard_files", files}};
  return m;
}

}  // namespace arthro::pipeline::internal
