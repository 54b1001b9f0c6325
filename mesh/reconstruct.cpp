#include "mesh/reconstruct.h"

#include <CGAL/Advancing_front_surface_reconstruction.h>
#include <CGAL/Implicit_surface_3.h>
#include <CGAL/IO/facets_in_complex_2_to_triangle_mesh.h>
#include <CGAL/Eigen_solver_traits.h>
#include <CGAL/Poisson_reconstruction_function.h>
#include <CGAL/Surface_mesh_default_triangulation_3.h>
#include <CGAL/make_surface_mesh.h>
#include <CGAL/property_map.h>

#include <Eigen/Dense>
#include <numeric>

#include "common/error.h"
#include "common/parallel.h"
#include "mesh/internal/cgal_mesh.h"
#include "mesh/internal/knn.h"
#include "mesh/normals.h"
#include "mesh/topology.h"

namespace arthro::mesh {

using internal::Kernel;
using internal::Point;
using internal::SurfaceMesh;
using internal::Vector;

namespace {

TriMesh poisson(const PointCloud& cloud, double spacing, const ReconstructConfig& config, Progress& progress) {
  if (!cloud.has_normals()) throw InputError("Poisson reconstruction needs normals; run cleanup (it estimates them) or use method advancing_front");
  using PointWithNormal = std::pair<Point, Vector>;
  std::vector<PointWithNormal> points(static_cast<std::size_t>(cloud.size()));
  for (Eigen::Index i = 0; i < cloud.size(); ++i)
    points[static_cast<std::size_t>(i)] = {Point(cloud.P(i, 0), cloud.P(i, 1), cloud.P(i, 2)), Vector(cloud.N(i, 0), cloud.N(i, 1), cloud.N(i, 2))};

  using Function = CGAL::Poisson_reconstruction_function<Kernel>;
  using Triangulation = CGAL::Surface_mesh_default_triangulation_3;
  using Complex = CGAL::Surface_mesh_complex_2_in_triangulation_3<Triangulation>;
  using Surface = CGAL::Implicit_surface_3<Kernel, Function>;

  Function function(points.begin(), points.end(), CGAL::First_of_pair_property_map<PointWithNormal>(),
                    CGAL::Second_of_pair_property_map<PointWithNormal>());
  {
    auto step = progress.step("poisson_solve");
    // Eigen's CG stops by default at machine precision; the tolerance is a config key.
    using Solver = CGAL::Eigen_solver_traits<Eigen::ConjugateGradient<CGAL::Eigen_sparse_symmetric_matrix<double>::EigenType>>;
    Solver solver;
    solver.solver().setTolerance(config.solver_tolerance);
    if (!function.compute_implicit_function(solver))
      throw ProcessError("Poisson solve failed (the linear solver did not converge); check that the normals are oriented consistently");
  }
  auto step = progress.step("poisson_contour");
  const Point inner = function.get_inner_point();
  const auto bounding = function.bounding_sphere();
  const double radius = std::sqrt(bounding.squared_radius());
  const double sphere_radius = 5.0 * radius;
  const double dichotomy = config.distance_spacings * spacing / 1000.0;
  Surface surface(function, Kernel::Sphere_3(inner, sphere_radius * sphere_radius), dichotomy / sphere_radius);
  CGAL::Surface_mesh_default_criteria_3<Triangulation> criteria(config.angle_rad * 180.0 / 3.14159265358979323846,
                                                                config.radius_spacings * spacing, config.distance_spacings * spacing);
  Triangulation triangulation;
  Complex complex(triangulation);
  CGAL::make_surface_mesh(complex, surface, criteria, CGAL::Manifold_with_boundary_tag());
  if (triangulation.number_of_vertices() == 0)
    throw ProcessError("Poisson contouring found no surface; the normals may point inward or the cloud may be too sparse for the spacing");
  SurfaceMesh mesh;
  CGAL::facets_in_complex_2_to_triangle_mesh(complex, mesh);
  // The mesher's output order follows the triangulation's memory addresses.
  return canonical_order(internal::to_tri_mesh(mesh));
}

TriMesh advancing_front(const PointCloud& cloud, Progress& progress) {
  auto step = progress.step("advancing_front");
  std::vector<Point> points(static_cast<std::size_t>(cloud.size()));
  for (Eigen::Index i = 0; i < cloud.size(); ++i) points[static_cast<std::size_t>(i)] = Point(cloud.P(i, 0), cloud.P(i, 1), cloud.P(i, 2));
  std::vector<std::array<std::size_t, 3>> facets;
  CGAL::advancing_front_surface_reconstruction(points.begin(), points.end(), std::back_inserter(facets));
  if (facets.empty()) throw ProcessError("advancing-front reconstruction produced no facets; the cloud may be too sparse or too noisy");
  TriMesh mesh;
  mesh.V = cloud.P;
  mesh.F.resize(static_cast<Eigen::Index>(facets.size()), 3);
  for (std::size_t f = 0; f < facets.size(); ++f)
    for (int k = 0; k < 3; ++k) mesh.F(static_cast<Eigen::Index>(f), k) = static_cast<int>(facets[f][static_cast<std::size_t>(k)]);
  return canonical_order(mesh);
}


}  // namespace

TriMesh reconstruct_surface(const PointCloud& cloud, double spacing_m, const ReconstructConfig& config, Progress& progress) {
  internal::seed_cgal_random();
  if (cloud.size() < 10) throw InputError("reconstruction needs at least 10 points, got " + std::to_string(cloud.size()));
  if (!(spacing_m > 0)) throw InputError("point spacing must be positive, got " + std::to_string(spacing_m) + " m");
  return config.method == ReconstructionMethod::poisson ? poisson(cloud, spacing_m, config, progress) : advancing_front(cloud, progress);
}

namespace {

// A height field's offset along the vertex normal at the vertex and its RMS residual.
struct HeightFit {
  double offset = 0.0, rms = -1.0;
};

// Least-squares solve of the design matrix A (scaled coordinates) for heights h; false if singular.
template <class Design>
bool solve_height(const Design& A, const Eigen::VectorXd& h, double scale, HeightFit& fit) {
  const Eigen::Matrix<double, Design::ColsAtCompileTime, 1> c = A.colPivHouseholderQr().solve(h);
  if (!c.allFinite()) return false;
  fit.offset = c[0] * scale;
  fit.rms = (A * c - h).norm() / std::sqrt(static_cast<double>(h.size())) * scale;
  return true;
}

// Least-squares height fields over the tangent plane (u, t) of a vertex p with normal w, through
// the first n rows of `local`: the quadric h(x, y) = c0 + c1 x + c2 y + c3 x^2 + c4 xy + c5 y^2,
// and with `cubic` (not null) also the quadric plus the four cubic terms, from one design matrix.
// Each gives c0 (the offset of the surface along w at p) and the RMS residual. False if the
// points do not surround p (the rim of a hole, where the fit would extrapolate) or the quadric
// is singular; a cubic that cannot be fitted (too few points, singular) is left with rms < 0.
bool fit_height(const Eigen::MatrixX3d& local, int n, const Eigen::Vector3d& p, const Eigen::Vector3d& u, const Eigen::Vector3d& t,
                const Eigen::Vector3d& w, HeightFit& quadric, HeightFit* cubic = nullptr) {
  if (n < 12) return false;
  double scale = 0;
  for (int i = 0; i < n; ++i) scale = std::max(scale, (local.row(i).transpose() - p).norm());
  if (scale <= 0) return false;
  Eigen::Matrix<double, Eigen::Dynamic, 10> A(n, 10);
  Eigen::VectorXd h(n);
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = (local.row(i).transpose() - p) / scale;
    const double x = d.dot(u), y = d.dot(t);
    A.row(i) << 1, x, y, x * x, x * y, y * y, x * x * x, x * x * y, x * y * y, y * y * y;
    h[i] = d.dot(w);
    centre += Eigen::Vector2d(x, y) / n;
  }
  if (centre.norm() > 0.25) return false;
  if (!solve_height(Eigen::Matrix<double, Eigen::Dynamic, 6>(A.leftCols<6>()), h, scale, quadric)) return false;
  if (cubic && !(n >= 20 && solve_height(A, h, scale, *cubic))) cubic->rms = -1.0;
  return true;
}

}  // namespace

int fit_to_points(TriMesh& mesh, const PointCloud& cloud, int neighbors, double max_distance_m, double max_offset_m, double refit_residual,
                  double cubic_residual) {
  if (neighbors < 12 || cloud.size() < 2 * neighbors) return 0;
  const internal::KnnIndex index(cloud.P);
  std::vector<std::pair<std::size_t, double>> found;
  const Eigen::MatrixX3d normals = vertex_normals(mesh);
  const double max_d2 = max_distance_m * max_distance_m;
  const auto nv = static_cast<std::size_t>(mesh.num_vertices());

  // Pass 1: a fit over the full neighbourhood of every vertex. Candidates come from twice the
  // neighbourhood; points whose normal disagrees with the vertex normal are the far side of a
  // thin wall (a fossa, a ridge) and are skipped. Neighbourhoods are kept, nearest first.
  std::vector<Eigen::MatrixX3d> hoods(nv);
  std::vector<double> offset(nv, 0.0), rms(nv, -1.0);
  parallel_for(nv, [&](std::size_t begin, std::size_t end) {
    std::vector<std::pair<std::size_t, double>> found;
    Eigen::MatrixX3d local(neighbors, 3);
    for (std::size_t v = begin; v < end; ++v) {
      const Eigen::Vector3d p = mesh.V.row(static_cast<Eigen::Index>(v)).transpose();
      const Eigen::Vector3d w = normals.row(static_cast<Eigen::Index>(v)).transpose();
      if (w.squaredNorm() < 0.5) continue;
      index.nearest(p, 2 * neighbors, found);
      int n = 0;
      double nearest_d2 = -1;
      for (const auto& [id, d2] : found) {
        if (n == neighbors) break;
        if (cloud.has_normals() && cloud.N.row(static_cast<Eigen::Index>(id)).dot(w) < 0.5) continue;
        if (nearest_d2 < 0) nearest_d2 = d2;
        local.row(n++) = cloud.P.row(static_cast<Eigen::Index>(id));
      }
      if (n < neighbors || nearest_d2 > max_d2) continue;
      const Eigen::Vector3d u = w.unitOrthogonal(), t = w.cross(u);
      HeightFit quadric, cubic;
      if (!fit_height(local, n, p, u, t, w, quadric, cubic_residual > 0 ? &cubic : nullptr)) continue;
      hoods[v] = local;
      // A cubic where its four more terms explain what the quadric leaves (the residual falls
      // to cubic_residual of the quadric's or below): a surface whose curvature changes across
      // the neighbourhood, as along a bone's ridges.
      const HeightFit& best = cubic.rms >= 0 && cubic.rms <= cubic_residual * quadric.rms ? cubic : quadric;
      offset[v] = best.offset;
      rms[v] = best.rms;
    }
  });
  std::vector<double> all_rms;
  for (double r : rms)
    if (r >= 0) all_rms.push_back(r);
  if (all_rms.empty()) return 0;
  std::nth_element(all_rms.begin(), all_rms.begin() + static_cast<std::ptrdiff_t>(all_rms.size() / 2), all_rms.end());
  const double noise = all_rms[all_rms.size() / 2];

  // Pass 2: where the surface bends faster than a quadric over the full neighbourhood can
  // follow (residual above refit_residual times the scan's typical one), refit with half the
  // points, down to 12.
  int moved = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    if (rms[v] < 0) continue;
    const Eigen::Vector3d p = mesh.V.row(static_cast<Eigen::Index>(v)).transpose();
    const Eigen::Vector3d w = normals.row(static_cast<Eigen::Index>(v)).transpose();
    const Eigen::Vector3d u = w.unitOrthogonal(), t = w.cross(u);
    double o = offset[v], r = rms[v];
    for (int m = neighbors / 2; r > refit_residual * noise && m >= 12; m /= 2) {
      HeightFit refit;
      if (!fit_height(hoods[v], m, p, u, t, w, refit)) break;
      o = refit.offset;
      r = refit.rms;
    }
    if (std::abs(o) > max_offset_m) continue;  // a fit that far off is not trusted
    mesh.V.row(static_cast<Eigen::Index>(v)) = (p + o * w).transpose();
    ++moved;
  }
  return moved;
}

}  // namespace arthro::mesh
