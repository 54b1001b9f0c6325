#pragma once
// Parametric implant families: named parameters with units, defaults and bounds, and the
// closed solid a parameter vector describes.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::mesh::implant {

/// One named parameter. Values are in `unit` ("mm" or "deg"); the name carries the unit too
/// (`capitellum_sagittal_radius_mm`).
struct Parameter {
  std::string name;
  std::string unit;
  double value = 0;  ///< default (anatomic starting point)
  double lower = 0, upper = 0;
  std::string meaning;
};

struct MakeOptions {
  /// Target edge length of the mesh [m]; the articular surface is sampled at least this finely.
  double edge_m = 0.5e-3;
};

/// A family of implants. `values` are given in the order of `parameters()`.
class Family {
 public:
  virtual ~Family() = default;
  virtual std::string name() const = 0;
  virtual std::string description() const = 0;
  /// The parameters with their defaults and bounds, in a fixed order.
  virtual std::vector<Parameter> parameters() const = 0;
  /// InputError naming the parameter(s) and values when `values` are out of bounds or cannot
  /// make a valid solid (ridges crossing, no room for the thickness, ...).
  virtual void check(const std::vector<double>& values) const = 0;
  /// The implant [m] in the family's frame (documented per family): closed, outward-oriented,
  /// manifold, free of self-intersections for every `values` that passes `check`.
  virtual TriMesh make(const std::vector<double>& values, const MakeOptions& options = {}) const = 0;
  /// The bone a surgeon removes to seat the implant [m], family frame: a closed solid that
  /// covers the implant's articular surface (plus a margin outside it) and stops short of its
  /// bed, so (bone − resection) ∪ implant is the implanted bone.
  virtual TriMesh resection(const std::vector<double>& values, const MakeOptions& options = {}) const = 0;
  /// Distance [m] from the point `p_I` (family frame [m]) to the articular surface of the
  /// implant `values` describe (beyond the surface's ends: to its rim). Used to fit the family
  /// to a native bone.
  virtual double articular_distance(const std::vector<double>& values, const Eigen::Vector3d& p_I) const = 0;
  /// When the articular surface is a surface of revolution about the joint's flexion axis: a
  /// point of that axis and its unit direction (family frame [m]); false otherwise.
  virtual bool flexion_axis(const std::vector<double>& values, Eigen::Vector3d& point_I, Eigen::Vector3d& direction_I) const {
    (void)values, (void)point_I, (void)direction_I;
    return false;
  }
};

/// The family called `name` (`distal_humerus`, `radial_head`); InputError listing the known
/// ones otherwise.
const Family& family(const std::string& name);
std::vector<std::string> family_names();

/// The default values of a family, in parameter order.
std::vector<double> default_values(const Family& family);

/// Index of the parameter called `name`, or -1.
int parameter_index(const Family& family, const std::string& name);

/// Canonical text of a parameter set ("family\nname=value\n..." in parameter order, shortest
/// round-trip numbers) and its SHA-256: the parameter hash files and caches carry.
std::string parameter_text(const Family& family, const std::vector<double>& values);
std::string parameter_hash(const Family& family, const std::vector<double>& values);

/// Checks bounds only: InputError naming the first parameter outside [lower, upper] or not
/// finite. Families call it first in `check`.
void check_bounds(const Family& family, const std::vector<double>& values);

}  // namespace arthro::mesh::implant
