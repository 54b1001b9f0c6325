#include "mesh/implant/install.h"

#include <cmath>

#include "common/error.h"
#include "mesh/boolean.h"
#include "mesh/topology.h"

namespace arthro::mesh::implant {

Placement placement_from_axes(const Eigen::Vector3d& origin_B, const Eigen::Vector3d& x_B, const Eigen::Vector3d& y_B,
                              const Eigen::Vector3d& z_B) {
  if (!origin_B.allFinite() || !x_B.allFinite() || !y_B.allFinite() || !z_B.allFinite())
    throw InputError("implant placement: the origin and axes must be finite");
  const Eigen::Vector3d x = x_B.normalized();
  Eigen::Vector3d y = y_B - y_B.dot(x) * x;
  if (!(x_B.norm() > 1e-12) || !(y.norm() > 0.1 * y_B.norm()) || !(y_B.norm() > 1e-12))
    throw InputError("implant placement: the x and y directions are zero or nearly parallel");
  y.normalize();
  Eigen::Vector3d z = x.cross(y);
  const double side = z.dot(z_B);
  if (!(std::abs(side) > 0.1 * z_B.norm()) || !(z_B.norm() > 1e-12))
    throw InputError("implant placement: the z direction is zero or lies in the x-y plane");
  if (side < 0) z = -z;
  Placement p;
  p.A_BI.col(0) = x;
  p.A_BI.col(1) = y;
  p.A_BI.col(2) = z;
  p.p_BI = origin_B;
  return p;
}

TriMesh place(const TriMesh& mesh_I, const Placement& placement) {
  TriMesh out = mesh_I;
  out.V = (mesh_I.V * placement.A_BI.transpose()).rowwise() + placement.p_BI.transpose();
  if (placement.mirrored()) out.F.col(1).swap(out.F.col(2));
  return out;
}

Installation install(const TriMesh& bone_B, const std::string& bone_name, const Family& family, const std::vector<double>& values,
                     const Placement& placement, const MakeOptions& options) {
  Installation out;
  out.implant = place(family.make(values, options), placement);
  const TriMesh cut = place(family.resection(values, options), placement);
  const TriMesh resected = boolean(bone_B, cut, BooleanOp::difference, "resecting " + bone_name + " for the " + family.name() + " implant");
  out.bone = canonical_order(boolean(resected, out.implant, BooleanOp::union_, "joining the " + family.name() + " implant to " + bone_name));
  out.implant_volume_m3 = signed_volume(out.implant);
  out.resected_volume_m3 = signed_volume(bone_B) - signed_volume(resected);
  return out;
}

}  // namespace arthro::mesh::implant
