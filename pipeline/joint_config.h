#pragma once
// Reading a joint spec (YAML) into sim::JointSpec. The format is documented in
// docs/joint_spec.md and by samples/elbow/joint.yaml. Numbers carry their unit in the key name
// (_mm, _deg, _N_per_mm, ...) and are converted to SI here, once.
#include <filesystem>
#include <string>
#include <vector>

#include "sim/joint.h"

namespace arthro::pipeline {

/// Reads the spec; `sets` are "dotted.key=value" overrides applied to the YAML before it is read
/// (list items are addressed by their name: "bones.humerus.contact_faces=1000"). Unknown keys,
/// missing keys, wrong types, out-of-range values and unknown bones throw InputError naming the
/// file, line and key (with the nearest valid key for a misspelling). Mesh paths are relative to
/// the spec's folder.
sim::JointSpec load_joint_spec(const std::filesystem::path& file, const std::vector<std::string>& sets = {});

/// The same from YAML text; `name` is the file name in messages, `base` the folder for paths.
sim::JointSpec load_joint_spec_text(const std::string& text, const std::string& name, const std::filesystem::path& base,
                                    const std::vector<std::string>& sets = {});

}  // namespace arthro::pipeline
