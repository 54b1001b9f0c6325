#pragma once
// The tests' ideal hinge, as a joint spec of meshes written to a folder.
#include <cmath>
#include <filesystem>

#include "mesh/mesh_io.h"
#include "sim/joint.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

namespace arthro::test {

// The hinge's two bones from mesh files, and their roles: a fixed groove with the humerus'
// landmarks (the proximal bone) and a 2 kg spool with the forearm's (the distal bone).
inline void set_hinge_bones(sim::JointSpec& spec, const std::filesystem::path& groove_file, const std::filesystem::path& spool_file,
                            double groove_cartilage_m, double spool_cartilage_m) {
  sim::BoneSpec groove;
  groove.name = "groove";
  groove.mesh_file = groove_file;
  groove.fixed = true;
  groove.contact_faces = 0;
  groove.cartilage_m = groove_cartilage_m;
  groove.landmarks_B = {{"medial_epicondyle", {0, 0, -0.02}}, {"lateral_epicondyle", {0, 0, 0.02}}, {"head_centre", {0, 0.3, 0}}};
  sim::BoneSpec spool;
  spool.name = "spool";
  spool.mesh_file = spool_file;
  spool.contact_faces = 0;
  spool.cartilage_m = spool_cartilage_m;
  spool.mass_kg = 2.0;
  spool.landmarks_B = {{"ulnar_styloid", {0, -0.25, 0}}, {"radial_styloid", {0, -0.25, 0.02}}};
  spec.anatomy.bones = {groove, spool};
  spec.anatomy.roles.proximal = "groove";
  spec.anatomy.roles.distal = "spool";
}

// A spool of radius 10 mm (cartilage shell 0.5 mm) lying in a groove of radius 10.5 mm, pressed
// in by gravity, turned by the flexion servo about its axis (z).
inline sim::JointSpec hinge_spec(const test::TempDir& dir) {
  mesh::write_mesh(dir / "groove.stl", test::trough(0.0105, 0.025, 96, 11));
  mesh::write_mesh(dir / "spool.stl", test::cylinder(0.010, 0.020, 128, 9));
  sim::JointSpec spec;
  spec.name = "ideal hinge";
  set_hinge_bones(spec, dir / "groove.stl", dir / "spool.stl", 0.0, 0.0005);
  spec.settle.duration_s = 0.2;
  spec.passive.max_flexion_rad = 90 * (M_PI / 180.0);
  spec.passive.min_flexion_rad = 0.0;
  spec.passive.hold_s = 0.1;
  spec.passive.servo = {0.5, 0.02, 2.0};
  return spec;
}

}  // namespace arthro::test
