#include "export/process_profile.h"

#include <cmath>

#include "common/error.h"

namespace arthro::exporter {

const std::vector<ProcessProfile>& process_profiles() {
  static const std::vector<ProcessProfile> profiles = {
      {"ebm_ti6al4v", "electron beam melting, Ti-6Al-4V powder", 0.8e-3, 0.6e-3, 0.05e-3},
      {"sla_resin", "stereolithography, photopolymer resin", 0.6e-3, 0.3e-3, 0.05e-3},
      {"fdm_pla", "fused deposition, PLA, 0.4 mm nozzle", 0.8e-3, 0.4e-3, 0.2e-3},
  };
  return profiles;
}

const ProcessProfile& process_profile(const std::string& name, const std::string& where) {
  std::string known;
  for (const ProcessProfile& p : process_profiles()) {
    if (p.name == name) return p;
    known += (known.empty() ? "" : ", ") + p.name;
  }
  throw InputError(where + ": unknown process profile '" + name + "' (known: " + known + ")");
}

void check_profile(const ProcessProfile& p, const std::string& where) {
  const auto positive = [&](double v, const char* key) {
    if (!std::isfinite(v) || v <= 0) throw InputError(where + ": " + key + " must be a positive length, got " + std::to_string(v * 1e3) + " mm");
  };
  positive(p.min_wall_m, "min_wall_mm");
  positive(p.min_feature_m, "min_feature_mm");
  positive(p.layer_m, "layer_mm");
  if (p.min_feature_m > p.min_wall_m)
    throw InputError(where + ": min_feature_mm " + std::to_string(p.min_feature_m * 1e3) + " is larger than min_wall_mm " +
                     std::to_string(p.min_wall_m * 1e3));
}

}  // namespace arthro::exporter
