#pragma once
// Triangle mesh and point cloud: the geometry every stage passes around.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace arthro {

/// A triangle mesh in SI units.
///   V  #V by 3 vertex positions [m]
///   F  #F by 3 vertex indices per face, counter-clockwise seen from outside
struct TriMesh {
  Eigen::MatrixX3d V;
  Eigen::MatrixX3i F;

  Eigen::Index num_vertices() const { return V.rows(); }
  Eigen::Index num_faces() const { return F.rows(); }
  bool empty() const { return F.rows() == 0; }
};

/// A point cloud in SI units.
///   P  #P by 3 positions [m]
///   N  #P by 3 unit normals, or 0 rows when the cloud has none
struct PointCloud {
  Eigen::MatrixX3d P;
  Eigen::MatrixX3d N;

  Eigen::Index size() const { return P.rows(); }
  bool has_normals() const { return N.rows() == P.rows() && P.rows() > 0; }
};

}  // namespace arthro
