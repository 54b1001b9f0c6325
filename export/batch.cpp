#include "export/batch.h"

#include "mesh/thickness.h"

namespace arthro::exporter {

Variant make_variant(const mesh::implant::Family& family, const std::vector<double>& values, const VariantOptions& options) {
  Variant v;
  v.parameter_hash = mesh::implant::parameter_hash(family, values);
  mesh::implant::MakeOptions make;
  make.edge_m = options.edge_m;
  const TriMesh made = family.make(values, make);
  Progress quiet;
  PrintRepairReport repaired = repair_for_print(made, options.repair, options.profile, quiet);
  v.mesh = std::move(repaired.mesh);
  v.fixes = std::move(repaired.fixes);
  v.check = std::move(repaired.check);
  v.min_thickness_m = options.profile != nullptr ? v.check.min_thickness_m : mesh::wall_thickness(v.mesh).min_m;
  return v;
}

}  // namespace arthro::exporter
