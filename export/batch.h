#pragma once
// One variant of a batch: a family member made, repaired, verified and measured.
#include <map>
#include <string>
#include <vector>

#include "common/tri_mesh.h"
#include "export/print_repair.h"
#include "export/printability.h"
#include "export/process_profile.h"
#include "mesh/implant/family.h"

namespace arthro::exporter {

struct VariantOptions {
  double edge_m = 0.5e-3;                    ///< mesh resolution
  const ProcessProfile* profile = nullptr;   ///< check against it when given
  PrintRepairConfig repair;
};

struct Variant {
  TriMesh mesh;                                ///< repaired, printable when `printable()`
  std::map<std::string, std::int64_t> fixes;   ///< what the repair pass changed (all 0 for a sound family)
  PrintCheck check;
  double min_thickness_m = 0;                  ///< thinnest wall, measured on the mesh
  std::string parameter_hash;
  bool printable() const { return check.printable(); }
};

/// Makes the family member `values`, passes it through the print repair and checks it (wall
/// thickness always; against the profile when given). Throws InputError for values the family
/// rejects; anything else is in the result.
Variant make_variant(const mesh::implant::Family& family, const std::vector<double>& values, const VariantOptions& options);

}  // namespace arthro::exporter
