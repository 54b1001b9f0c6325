#include "pipeline/config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "common/error.h"
#include "common/read_file.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/internal/yaml_reader.h"
#include "common/units.h"
#include "mesh/mesh_io.h"

namespace arthro::pipeline {

namespace {

constexpr double kLengthScale = 1e-3;  // keys ending _mm hold millimetres; structs hold metres

std::string line_of(const YAML::Node& node) { return "line " + std::to_string(node.Mark().line + 1); }

// Reads one YAML mapping into a config struct through its visit() member.
class YamlReader {
 public:
  YamlReader(const YAML::Node& node, std::string file, std::string prefix, std::filesystem::path base)
      : node_(node), file_(std::move(file)), prefix_(std::move(prefix)), base_(std::move(base)) {}

  template <class T>
  void operator()(const char* key, T& field, const char* /*doc*/, double lo = -std::numeric_limits<double>::infinity(),
                  double hi = std::numeric_limits<double>::infinity()) {
    known_.push_back(key);
    const YAML::Node value = node_[key];
    if (!value) return;
    if constexpr (std::is_same_v<T, bool>) {
      field = as<bool>(value, key, "true or false");
    } else if constexpr (std::is_integral_v<T>) {
      const double v = as<double>(value, key, "an integer");
      if (v != std::floor(v)) fail(value, key, "expected an integer, got " + value.Scalar());
      check_range(value, key, v, lo, hi);
      field = static_cast<T>(v);
    } else {
      const double v = as<double>(value, key, "a number");
      check_range(value, key, v, lo, hi);
      field = v;
    }
  }

  void length(const char* key, double& field_m, const char* doc, double lo_mm, double hi_mm) {
    double mm = field_m / kLengthScale;
    (*this)(key, mm, doc, lo_mm, hi_mm);
    field_m = mm * kLengthScale;
  }

  void angle(const char* key, double& field_rad, const char* doc, double lo_deg, double hi_deg) {
    double deg = field_rad / kDegToRad;
    (*this)(key, deg, doc, lo_deg, hi_deg);
    field_rad = deg * kDegToRad;
  }

  template <class E>
  void choice(const char* key, E& field, std::initializer_list<std::pair<const char*, E>> options, const char* /*doc*/) {
    known_.push_back(key);
    const YAML::Node value = node_[key];
    if (!value) return;
    const std::string text = as<std::string>(value, key, "a name");
    std::vector<std::string> names;
    for (const auto& [name, e] : options) {
      if (text == name) { field = e; return; }
      names.emplace_back(name);
    }
    std::string list;
    for (const auto& n : names) {
      if (!list.empty()) list += ", ";
      list += n;
    }
    fail(value, key, "unknown value '" + text + "' (expected one of " + list + ")");
  }

  template <class Sub>
  void section(const char* key, Sub& sub, const char* /*doc*/) {
    known_.push_back(key);
    const YAML::Node value = node_[key];
    if (!value || value.IsNull()) return;
    if (!value.IsMap()) fail(value, key, "expected a mapping of keys");
    YamlReader inner(value, file_, prefix_ + key + ".", base_);
    sub.visit(inner);
    if constexpr (std::is_same_v<Sub, mesh::DecimateConfig>) inner.region(sub.roi);
    inner.reject_unknown();
  }

  void reject_unknown() const {
    internal::reject_duplicate_keys(node_, file_, prefix_);
    for (const auto& entry : node_) {
      const std::string key = entry.first.as<std::string>();
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      throw InputError(file_, line_of(entry.first), unknown_key_message(key, known_, prefix_));
    }
  }

  // decimate.roi: spheres [{centre_mm: [x, y, z], radius_mm: r}], boxes [{min_mm, max_mm}],
  // near_mesh: PATH, near_distance_mm: d.
  void region(mesh::RegionOfInterest& roi) {
    known_.push_back("roi");
    const YAML::Node node = node_["roi"];
    if (!node || node.IsNull()) return;
    if (!node.IsMap()) fail(node, "roi", "expected a mapping with spheres, boxes, near_mesh, near_distance_mm");
    const std::string at = prefix_ + "roi.";
    for (const auto& entry : node) {
      const std::string key = entry.first.as<std::string>();
      static const std::vector<std::string> kKeys = {"spheres", "boxes", "near_mesh", "near_distance_mm"};
      if (std::find(kKeys.begin(), kKeys.end(), key) == kKeys.end()) {
        const std::string near = nearest_key(key, kKeys);
        throw InputError(file_, line_of(entry.first), "unknown key '" + at + key + "'" + (near.empty() ? "" : " (did you mean '" + at + near + "'?)"));
      }
    }
    auto vec3 = [&](const YAML::Node& n, const std::string& key) {
      if (!n || !n.IsSequence() || n.size() != 3) fail(n ? n : node, key, "expected [x, y, z] in mm");
      Eigen::Vector3d v;
      for (int k = 0; k < 3; ++k) v[k] = finite(n[static_cast<std::size_t>(k)], key) * kLengthScale;
      return v;
    };
    if (const YAML::Node s = node["spheres"]) {
      if (!s.IsSequence()) fail(s, at + "spheres", "expected a list");
      for (const auto& item : s) {
        mesh::Sphere sphere;
        sphere.centre_m = vec3(item["centre_mm"], at + "spheres.centre_mm");
        sphere.radius_m = finite(item["radius_mm"], at + "spheres.radius_mm") * kLengthScale;
        if (!(sphere.radius_m > 0)) fail(item, at + "spheres.radius_mm", "must be positive");
        roi.spheres.push_back(sphere);
      }
    }
    if (const YAML::Node b = node["boxes"]) {
      if (!b.IsSequence()) fail(b, at + "boxes", "expected a list");
      for (const auto& item : b) {
        mesh::Box box{vec3(item["min_mm"], at + "boxes.min_mm"), vec3(item["max_mm"], at + "boxes.max_mm")};
        if (!(box.min_m.array() < box.max_m.array()).all()) fail(item, at + "boxes", "min_mm must be below max_mm on every axis");
        roi.boxes.push_back(box);
      }
    }
    if (const YAML::Node m = node["near_mesh"]) {
      std::filesystem::path path = as<std::string>(m, (at + "near_mesh").c_str(), "a mesh file path");
      if (path.is_relative()) path = base_ / path;
      roi.near_mesh = mesh::read_mesh(path, LengthUnit::mm);
      roi.near_distance_m = finite(node["near_distance_mm"], at + "near_distance_mm") * kLengthScale;
      if (!(roi.near_distance_m > 0)) fail(node["near_distance_mm"], at + "near_distance_mm", "must be positive");
    }
  }

 private:
  template <class T>
  T as(const YAML::Node& value, const std::string& key, const char* expected) {
    if (!value.IsScalar()) fail(value, key, std::string("expected ") + expected);
    try {
      return value.as<T>();
    } catch (const YAML::Exception&) {
      fail(value, key, std::string("expected ") + expected + ", got '" + value.Scalar() + "'");
    }
  }
  double finite(const YAML::Node& value, const std::string& key) {
    if (!value) throw InputError(file_, "", "missing key '" + key + "'");
    const double v = as<double>(value, key, "a number");
    if (!std::isfinite(v)) fail(value, key, "must be finite, got " + value.Scalar());
    return v;
  }
  void check_range(const YAML::Node& value, const std::string& key, double v, double lo, double hi) {
    if (!std::isfinite(v)) fail(value, key, "must be finite, got " + value.Scalar());
    if (v < lo || v > hi) {
      std::ostringstream m;
      m << "value " << value.Scalar() << " is outside [" << lo << ", " << hi << "]";
      fail(value, key, m.str());
    }
  }
  [[noreturn]] void fail(const YAML::Node& value, const std::string& key, const std::string& message) const {
    const std::string full = key.find('.') == std::string::npos ? prefix_ + key : key;
    throw InputError(file_, value.IsDefined() ? line_of(value) : "", "key '" + full + "': " + message);
  }

  YAML::Node node_;
  std::string file_;
  std::string prefix_;
  std::filesystem::path base_;
  std::vector<std::string> known_;
};

std::string number(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

// Prints every key with its default, and unit, range and meaning as a comment.
class DefaultsPrinter {
 public:
  explicit DefaultsPrinter(std::ostringstream& out, int indent = 0) : out_(out), indent_(indent) {}

  template <class T>
  void operator()(const char* key, const T& field, const char* doc, double lo = -std::numeric_limits<double>::infinity(),
                  double hi = std::numeric_limits<double>::infinity()) {
    std::string value;
    if constexpr (std::is_same_v<T, bool>) value = field ? "true" : "false";
    else value = number(static_cast<double>(field));
    line(key, value, doc, lo, hi, "");
  }
  void length(const char* key, const double& field_m, const char* doc, double lo, double hi) { line(key, number(field_m / kLengthScale), doc, lo, hi, "mm"); }
  void angle(const char* key, const double& field_rad, const char* doc, double lo, double hi) { line(key, number(field_rad / kDegToRad), doc, lo, hi, "deg"); }
  template <class E>
  void choice(const char* key, const E& field, std::initializer_list<std::pair<const char*, E>> options, const char* doc) {
    std::string value, list;
    for (const auto& [name, e] : options) {
      if (e == field) value = name;
      if (!list.empty()) list += '|';
      list += name;
    }
    out_ << std::string(static_cast<std::size_t>(indent_), ' ') << key << ": " << value << "  # " << doc << " (" << list << ")\n";
  }
  template <class Sub>
  void section(const char* key, Sub& sub, const char* doc) {
    out_ << std::string(static_cast<std::size_t>(indent_), ' ') << key << ":  # " << doc << "\n";
    DefaultsPrinter inner(out_, indent_ + 2);
    sub.visit(inner);
    if constexpr (std::is_same_v<Sub, mesh::DecimateConfig>)
      out_ << std::string(static_cast<std::size_t>(indent_ + 2), ' ')
           << "# roi: {spheres: [{centre_mm: [x, y, z], radius_mm: r}], boxes: [{min_mm: [..], max_mm: [..]}], near_mesh: PATH, near_distance_mm: d}\n";
  }

 private:
  void line(const char* key, const std::string& value, const char* doc, double lo, double hi, const char* unit) {
    out_ << std::string(static_cast<std::size_t>(indent_), ' ') << key << ": " << value << "  # " << doc;
    if (std::isfinite(lo) || std::isfinite(hi)) out_ << " [" << number(lo) << ", " << number(hi) << "]";
    if (*unit) out_ << " " << unit;
    out_ << "\n";
  }
  std::ostringstream& out_;
  int indent_;
};

class JsonWriter {
 public:
  explicit JsonWriter(nlohmann::json& out) : out_(out) {}
  template <class T>
  void operator()(const char* key, const T& field, const char*, double = 0, double = 0) { out_[key] = field; }
  void length(const char* key, const double& field_m, const char*, double, double) { out_[key] = field_m / kLengthScale; }
  void angle(const char* key, const double& field_rad, const char*, double, double) { out_[key] = field_rad / kDegToRad; }
  template <class E>
  void choice(const char* key, const E& field, std::initializer_list<std::pair<const char*, E>> options, const char*) {
    for (const auto& [name, e] : options)
      if (e == field) out_[key] = name;
  }
  template <class Sub>
  void section(const char* key, Sub& sub, const char*) {
    nlohmann::json inner = nlohmann::json::object();
    JsonWriter writer(inner);
    sub.visit(writer);
    if constexpr (std::is_same_v<Sub, mesh::DecimateConfig>) {
      nlohmann::json roi;
      roi["spheres"] = sub.roi.spheres.size();
      roi["boxes"] = sub.roi.boxes.size();
      roi["near_mesh"] = sub.roi.near_mesh.has_value();
      if (sub.roi.near_mesh) roi["near_distance_mm"] = sub.roi.near_distance_m / kLengthScale;
      inner["roi"] = roi;
    }
    out_[key] = inner;
  }

 private:
  nlohmann::json& out_;
};

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string nearest_key(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance) { best_distance = d; best = c; }
  }
  // Close means at most a third of the word changed (and at least one edit allowed).
  return best_distance <= std::max<std::size_t>(2, word.size() / 3) ? best : "";
}

std::string unknown_key_message(const std::string& key, const std::vector<std::string>& known, const std::string& prefix) {
  std::string message = "unknown key '" + prefix + key + "'";
  const std::string near = nearest_key(key, known);
  if (!near.empty()) return message + " (did you mean '" + prefix + near + "'?)";
  std::string list;
  for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
  return message + " (valid here: " + list + ")";
}

void load_config_text(const std::string& text, const std::string& name, const std::filesystem::path& base, mesh::ScanToSurfaceConfig& config) {
  const YAML::Node root = internal::load_yaml(text, name);
  if (root.IsNull()) return;  // an empty file keeps every default
  if (!root.IsMap()) throw InputError(name, "line 1", "a config is a mapping of sections (cleanup, reconstruct, ...)");
  internal::guard_yaml(name, [&] {
    YamlReader reader(root, name, "", base);
    config.visit(reader);
    reader.reject_unknown();
  });
}

void load_config(const std::filesystem::path& file, mesh::ScanToSurfaceConfig& config) {
  load_config_text(read_file(file, "config file"), file.string(), file.parent_path(), config);
}

std::string config_defaults_yaml(const mesh::ScanToSurfaceConfig& config) {
  std::ostringstream out;
  out << "# arthro reconstruct config (--config FILE): every key with its default\n";
  DefaultsPrinter printer(out);
  const_cast<mesh::ScanToSurfaceConfig&>(config).visit(printer);
  return out.str();
}

nlohmann::json config_json(mesh::ScanToSurfaceConfig config) {
  nlohmann::json out = nlohmann::json::object();
  JsonWriter writer(out);
  config.visit(writer);
  return out;
}

}  // namespace arthro::pipeline
