#pragma once
// `arthro joint adapt`: a template joint spec carried onto a new patient's bones. Each template
// bone is registered onto the patient's (mesh/register.h: a similarity from frame-free starts,
// then affine, quadratic and a smooth field; the template mirrored first when the patient's arm
// is the other side), and everything the spec places on that bone goes with it: landmarks,
// attachments and via points, articular and shaft regions, the joint centre. The forearm bones
// are then placed on the humerus by their articular surfaces: each one's articular points,
// carried by its own registration, are fitted rigidly onto the same points carried by the bone
// they meet (the humerus, or the ulna for the radius's notch). Masses scale with bone volume.
// The patient's spec and its bone meshes (each in its new body frame: the template's frame,
// turned and moved onto the patient) are written only when every bone fits within the bounds.
#include <string>
#include <vector>

#include "pipeline/display.h"

namespace arthro::pipeline {

struct AdaptOptions {
  std::string template_spec;
  std::vector<std::string> bones;  ///< NAME=MESH, one per bone of the template
  std::string out;                 ///< the patient's spec; its meshes beside it, OUT_STEM.BONE.stl
  std::string json_path;           ///< the report (FILE or -)
  std::string units = "mm";        ///< of the patient's meshes
  std::string side;                ///< left, right, or empty: decided by which fits better
  double max_p95_mm = 1.0;         ///< registration bounds: the larger direction's p95 ...
  double max_distance_mm = 3.0;    ///< ... and its largest distance
  /// ... and the affine map's largest axis scale over its smallest: bones of one name differ
  /// between people in size and proportion by far less than one bone differs from another
  /// (the sample's humerus fitted to its ulna: 2.25; patient2's bones: 1.12-1.15).
  double max_anisotropy = 1.6;
  int faces = 7000;                ///< both surfaces decimated to at most this for the registration
};

/// Returns 0; InputError for bad options or inputs (exit 2), ProcessError when a bone does not
/// fit (exit 1): in either case nothing is written (the report, when asked for, says what failed).
int run_joint_adapt(const AdaptOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
