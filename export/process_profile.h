#pragma once
// Manufacturing process profiles: the limits a part must respect to print with a process.
#include <string>
#include <vector>

namespace arthro::exporter {

/// Limits of one process. The built-in values are typical design-guide figures for each
/// process, not a qualification of any machine: use the overrides for your own.
struct ProcessProfile {
  std::string name;         ///< key used on the command line (`ebm_ti6al4v`)
  std::string description;  ///< process and material
  double min_wall_m = 0;     ///< thinnest wall the process builds reliably [m]
  double min_feature_m = 0;  ///< thinnest detail it resolves at all [m] (≤ min_wall_m)
  double layer_m = 0;        ///< layer thickness [m]
};

/// The built-in profiles: ebm_ti6al4v (electron beam melting, Ti-6Al-4V: wall 0.8 mm, feature
/// 0.6 mm, layer 0.05 mm), sla_resin (wall 0.6 mm, feature 0.3 mm, layer 0.05 mm) and fdm_pla
/// (0.4 mm nozzle: wall 0.8 mm, feature 0.4 mm, layer 0.2 mm).
const std::vector<ProcessProfile>& process_profiles();

/// The profile called `name`; InputError naming `where` and listing the known ones otherwise.
const ProcessProfile& process_profile(const std::string& name, const std::string& where = "--profile");

/// Checks a (possibly overridden) profile's numbers: positive, feature ≤ wall. InputError naming
/// `where` otherwise.
void check_profile(const ProcessProfile& profile, const std::string& where);

}  // namespace arthro::exporter
