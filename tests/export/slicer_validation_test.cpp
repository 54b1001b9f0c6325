// The parts arthro writes, checked by tools nobody here wrote: admesh reports nothing to fix and
// PrusaSlicer loads them as manifold and slices them to G-code. scripts/install-deps.sh installs
// both; a missing tool fails the test rather than skipping it.
#include <gtest/gtest.h>

#include <regex>

#include "export/print_repair.h"
#include "export/write_part.h"
#include "mesh/implant/family.h"
#include "mesh/mesh_io.h"
#include "support/run_cli.h"
#include "support/temp_dir.h"

namespace arthro::exporter {
namespace {

using test::TempDir;
namespace fs = std::filesystem;

// The numbers admesh reports for a file that needs no repair, as "label : original final".
void expect_admesh_clean(const fs::path& stl) {
  const auto r = test::run_command("admesh " + stl.string());
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* label : {"Degenerate facets", "Edges fixed", "Facets removed", "Facets added", "Facets reversed", "Backwards edges", "Normals fixed"}) {
    const std::regex re(std::string(label) + "\\s*:\\s*(\\d+)");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(r.out, m, re)) << label << "\n" << r.out;
    EXPECT_EQ(m[1].str(), "0") << stl << ": admesh " << label;
  }
  const std::regex disconnected("Total disconnected facets\\s*:\\s*(\\d+)\\s+(\\d+)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, disconnected)) << r.out;
  EXPECT_EQ(m[1].str(), "0") << stl;
}

// PrusaSlicer's --info names every repair it had to make (facets_reversed, open_edges, ...);
// a clean part has none and is manifold; then it slices to G-code.
void expect_prusa_slices(const fs::path& part, const fs::path& gcode, const std::string& extra = "") {
  const auto info = test::run_command("prusa-slicer --info " + part.string());
  ASSERT_EQ(info.code, 0) << info.out;
  EXPECT_NE(info.out.find("manifold = yes"), std::string::npos) << part << "\n" << info.out;
  for (const char* repair : {"degenerate_facets", "edges_fixed", "facets_removed", "facets_added", "facets_reversed", "backwards_edges", "open_edges"})
    EXPECT_EQ(info.out.find(repair), std::string::npos) << part << ": PrusaSlicer reports " << repair << "\n" << info.out;
  // A 500 mm bed: whole bones are longer than the default printer's.
  const auto slice = test::run_command("prusa-slicer --export-gcode --bed-shape 0x0,500x0,500x500,0x500 --max-print-height 500 " + extra +
                                       " --output " + gcode.string() + " " + part.string());
  EXPECT_EQ(slice.code, 0) << slice.out;
  EXPECT_NE(slice.out.find("Slicing result exported"), std::string::npos) << slice.out;
  EXPECT_EQ(slice.out.find("repair"), std::string::npos) << slice.out;
  EXPECT_GT(fs::file_size(gcode), 1000u);
}

TEST(SlicerValidation, tools_are_installed) {
  EXPECT_EQ(test::run_command("admesh --version").code, 0);
  EXPECT_EQ(test::run_command("prusa-slicer --help").code, 0);
}

TEST(SlicerValidation, repaired_sample_bones_pass_admesh_and_slice) {
  TempDir dir;
  for (const char* bone : {"radius", "ulna", "humerus"}) {
    const TriMesh m = mesh::read_mesh(test::source_path(std::string("samples/elbow/truth/") + bone + "_truth.stl"), LengthUnit::mm);
    Progress progress;
    const PrintRepairReport r = repair_for_print(m, {}, nullptr, progress);
    ASSERT_TRUE(r.printable()) << bone << ": " << r.check.problems();
    const fs::path stl = dir / (std::string(bone) + ".stl");
    write_part(stl, r.mesh, {});
    expect_admesh_clean(stl);
    expect_prusa_slices(stl, dir / (std::string(bone) + ".gcode"));
  }
}

TEST(SlicerValidation, implants_in_stl_and_3mf_pass_admesh_and_slice) {
  TempDir dir;
  for (const std::string& name : mesh::implant::family_names()) {
    const auto& family = mesh::implant::family(name);
    const TriMesh m = family.make(mesh::implant::default_values(family));
    PartWriteOptions o;
    o.parameter_hash = mesh::implant::parameter_hash(family, mesh::implant::default_values(family));
    write_part(dir / (name + ".stl"), m, o);
    write_part(dir / (name + ".3mf"), m, o);
    expect_admesh_clean(dir / (name + ".stl"));
    expect_prusa_slices(dir / (name + ".stl"), dir / (name + "_stl.gcode"));
    expect_prusa_slices(dir / (name + ".3mf"), dir / (name + "_3mf.gcode"));
  }
}

TEST(SlicerValidation, the_repaired_defective_multibody_passes_where_the_original_needs_repair) {
  TempDir dir;
  const fs::path original = test::source_path("tests/data/defective_stl/trimesh_multibody.stl");
  const auto before = test::run_command("prusa-slicer --info " + original.string());
  EXPECT_NE(before.out.find("facets_reversed"), std::string::npos) << before.out;  // the defect is real
  Progress progress;
  const PrintRepairReport r = repair_for_print(mesh::read_mesh(original, LengthUnit::mm), {}, nullptr, progress);
  ASSERT_TRUE(r.printable());
  write_part(dir / "mb.stl", r.mesh, {});
  expect_admesh_clean(dir / "mb.stl");
  // The part is 1 mm across: scaled to slice; its two bodies float apart, so each goes on the bed.
  expect_prusa_slices(dir / "mb.stl", dir / "mb.gcode", "--scale 50 --split");
}

}  // namespace
}  // namespace arthro::exporter
