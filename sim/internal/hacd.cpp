// HACD (hierarchical approximate convex decomposition) behind sim/convex_decomposition.h.
#include <HACD/hacdHACD.h>

#include "common/error.h"
#include "sim/convex_decomposition.h"

namespace arthro::sim {

std::vector<TriMesh> convex_decomposition(const TriMesh& mesh, int clusters, double concavity_m) {
  std::vector<HACD::Vec3<HACD::Real>> points;
  std::vector<HACD::Vec3<long>> triangles;
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) points.emplace_back(mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) triangles.emplace_back(mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2));
  const double extent = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).maxCoeff();
  HACD::HACD hacd;
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(triangles.data());
  hacd.SetNTriangles(triangles.size());
  hacd.SetCompacityWeight(0.1);
  hacd.SetVolumeWeight(0.0);
  hacd.SetNClusters(static_cast<std::size_t>(clusters));
  hacd.SetNVerticesPerCH(100);
  hacd.SetScaleFactor(1000.0);  // HACD normalises the mesh's extent to this before measuring concavity
  hacd.SetConcavity(concavity_m / extent * 1000.0);
  hacd.SetAddExtraDistPoints(false);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(false);
  if (!hacd.Compute()) throw ProcessError("convex decomposition (HACD) failed");
  std::vector<TriMesh> hulls;
  for (std::size_t c = 0; c < hacd.GetNClusters(); ++c) {
    std::vector<HACD::Vec3<HACD::Real>> hp(hacd.GetNPointsCH(c));
    std::vector<HACD::Vec3<long>> ht(hacd.GetNTrianglesCH(c));
    hacd.GetCH(c, hp.data(), ht.data());
    TriMesh h;
    h.V.resize(static_cast<Eigen::Index>(hp.size()), 3);
    h.F.resize(static_cast<Eigen::Index>(ht.size()), 3);
    for (std::size_t i = 0; i < hp.size(); ++i) h.V.row(static_cast<Eigen::Index>(i)) << hp[i].X(), hp[i].Y(), hp[i].Z();
    for (std::size_t i = 0; i < ht.size(); ++i)
      h.F.row(static_cast<Eigen::Index>(i)) << static_cast<int>(ht[i].X()), static_cast<int>(ht[i].Y()), static_cast<int>(ht[i].Z());
    hulls.push_back(std::move(h));
  }
  return hulls;
}

}  // namespace arthro::sim
