#pragma once
// The typed YAML mapping reader the spec and parameter readers share. Private to pipeline/:
// yaml-cpp stays out of every public header.
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "common/error.h"
#include "pipeline/config.h"

namespace arthro::pipeline::internal {

constexpr double kInf = std::numeric_limits<double>::infinity();

// yaml-cpp keeps one of two equal keys silently, so which value was meant is unknowable: an
// InputError naming both lines. `prefix` is the mapping's dotted path with a trailing dot.
inline void reject_duplicate_keys(const YAML::Node& map, const std::string& file, const std::string& prefix) {
  std::vector<std::pair<std::string, int>> seen;
  for (const auto& entry : map) {
    if (!entry.first.IsScalar()) continue;
    const std::string key = entry.first.Scalar();
    for (const auto& [other, line] : seen)
      if (other == key)
        throw InputError(file, "line " + std::to_string(entry.first.Mark().line + 1),
                         "key '" + prefix + key + "' appears twice (first on line " + std::to_string(line + 1) + ")");
    seen.emplace_back(key, entry.first.Mark().line);
  }
}

// One YAML mapping: typed getters that record the keys they read, so that done()
// can reject everything else with the nearest valid key.
class Reader {
 public:
  Reader(YAML::Node node, std::string file, std::string path) : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {
    if (!node_.IsMap()) fail(node_, "", "expected a mapping of keys");
  }

  bool has(const char* key) {
    known_.emplace_back(key);
    return static_cast<bool>(node_[key]);
  }

  double number(const char* key, double fallback, double lo = -kInf, double hi = kInf) {
    if (!has(key)) return fallback;
    return scalar_number(node_[key], key, lo, hi);
  }
  double required_number(const char* key, double lo = -kInf, double hi = kInf) {
    if (!has(key)) missing(key);
    return scalar_number(node_[key], key, lo, hi);
  }
  int integer(const char* key, int fallback, int lo, int hi) {
    if (!has(key)) return fallback;
    const double v = scalar_number(node_[key], key, lo, hi);
    if (v != std::floor(v)) fail(node_[key], key, "expected an integer, got " + node_[key].Scalar());
    return static_cast<int>(v);
  }
  bool boolean(const char* key, bool fallback) {
    if (!has(key)) return fallback;
    const YAML::Node v = node_[key];
    if (!v.IsScalar()) fail(v, key, "expected true or false");
    try {
      return v.as<bool>();
    } catch (const YAML::Exception&) {
      fail(v, key, "expected true or false, got '" + v.Scalar() + "'");
    }
  }
  std::string text(const char* key, const std::string& fallback) {
    if (!has(key)) return fallback;
    const YAML::Node v = node_[key];
    if (!v.IsScalar() || v.Scalar().empty()) fail(v, key, "expected a name");
    return v.Scalar();
  }
  std::string required_text(const char* key) {
    if (!has(key)) missing(key);
    return text(key, "");
  }
  Eigen::Vector3d vec3(const char* key, double scale) {
    if (!has(key)) missing(key);
    return vec3_of(node_[key], key, scale);
  }
  Eigen::Vector3d vec3_of(const YAML::Node& n, const std::string& key, double scale) {
    if (!n.IsSequence() || n.size() != 3) fail(n, key, "expected [x, y, z]");
    Eigen::Vector3d v;
    for (std::size_t k = 0; k < 3; ++k) v[static_cast<Eigen::Index>(k)] = scalar_number(n[k], key, -kInf, kInf) * scale;
    return v;
  }
  double vec_item(const YAML::Node& n, const std::string& key) { return scalar_number(n, key, -kInf, kInf); }
  std::vector<double> numbers(const char* key, const std::vector<double>& fallback, double lo, double hi) {
    if (!has(key)) return fallback;
    const YAML::Node n = node_[key];
    if (!n.IsSequence()) fail(n, key, "expected a list of numbers");
    std::vector<double> out;
    for (const auto& item : n) out.push_back(scalar_number(item, key, lo, hi));
    return out;
  }
  std::vector<std::string> names(const char* key) {
    std::vector<std::string> out;
    if (!has(key)) return out;
    const YAML::Node n = node_[key];
    if (!n.IsSequence()) fail(n, key, "expected a list of names");
    for (const auto& item : n) {
      if (!item.IsScalar()) fail(item, key, "expected a name");
      out.push_back(item.Scalar());
    }
    return out;
  }
  Reader child(const char* key) {
    has(key);
    const YAML::Node n = node_[key];
    if (!n || n.IsNull()) return Reader(YAML::Node(YAML::NodeType::Map), file_, at(key));
    return Reader(n, file_, at(key));
  }
  bool has_child(const char* key) { return has(key) && !node_[key].IsNull(); }
  std::vector<YAML::Node> list(const char* key) {
    std::vector<YAML::Node> out;
    if (!has(key) || node_[key].IsNull()) return out;
    const YAML::Node n = node_[key];
    if (!n.IsSequence()) fail(n, key, "expected a list");
    for (const auto& item : n) out.push_back(item);
    return out;
  }
  YAML::Node raw(const char* key) {
    has(key);
    return node_[key];
  }

  void done() const {
    reject_duplicate_keys(node_, file_, path_.empty() ? "" : path_ + ".");
    for (const auto& entry : node_) {
      if (!entry.first.IsScalar()) throw InputError(file_, line(entry.first), "a key must be a name, not a list or mapping");
      const std::string key = entry.first.Scalar();
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      throw InputError(file_, line(entry.first), unknown_key_message(key, known_, path_.empty() ? "" : path_ + "."));
    }
  }

  [[noreturn]] void fail(const YAML::Node& n, const std::string& key, const std::string& message) const {
    throw InputError(file_, n.IsDefined() ? line(n) : line(node_), "key '" + at(key) + "': " + message);
  }
  [[noreturn]] void missing(const std::string& key) const { throw InputError(file_, line(node_), "missing key '" + at(key) + "'"); }
  const std::string& file() const { return file_; }
  std::string at(const std::string& key) const { return path_.empty() ? key : key.empty() ? path_ : path_ + "." + key; }

 private:
  static std::string line(const YAML::Node& n) { return "line " + std::to_string(n.Mark().line + 1); }
  double scalar_number(const YAML::Node& v, const std::string& key, double lo, double hi) const {
    if (!v.IsScalar()) fail(v, key, "expected a number");
    double x = 0;
    try {
      x = v.as<double>();
    } catch (const YAML::Exception&) {
      fail(v, key, "expected a number, got '" + v.Scalar() + "'");
    }
    if (!std::isfinite(x)) fail(v, key, "must be finite, got " + v.Scalar());
    if (x < lo || x > hi) {
      std::ostringstream m;
      m << "value " << v.Scalar() << " is outside [" << lo << ", " << hi << "]";
      fail(v, key, m.str());
    }
    return x;
  }

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::vector<std::string> known_;
};

// Parses a whole YAML document; a syntax error is an InputError naming the file and line.
inline YAML::Node load_yaml(const std::string& text, const std::string& name) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(name, "line " + std::to_string(e.mark.line + 1), "not valid YAML: " + e.msg);
  }
}

// Runs a parser over a loaded document. yaml-cpp raises for shapes the readers' checks did
// not anticipate (a key that is itself a mapping); those become InputErrors naming the line.
template <class Parse>
auto guard_yaml(const std::string& name, Parse&& parse) -> decltype(parse()) {
  try {
    return parse();
  } catch (const YAML::Exception& e) {
    throw InputError(name, "line " + std::to_string(e.mark.line + 1), "unexpected YAML structure: " + e.msg);
  }
}

}  // namespace arthro::pipeline::internal
