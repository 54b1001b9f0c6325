#!/usr/bin/python3
"""Open3D's usual scan-to-mesh recipe, the peer arthro is compared with in the same run:
statistical outlier removal, normals (given or estimated), screened Poisson depth 9, density
trim (lowest 1 %), quadric decimation to a face budget. Prints one JSON line of step timings.
Needs Debian's python3-open3d (it installs for /usr/bin/python3)."""
import json, sys, time
import numpy as np
import open3d as o3d

scan, out, faces = sys.argv[1], sys.argv[2], int(sys.argv[3])
t = {}
t0 = time.perf_counter()
data = np.loadtxt(scan)
pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(data[:, :3]))
if data.shape[1] >= 6:
    pcd.normals = o3d.utility.Vector3dVector(data[:, 3:6])
t["read"] = time.perf_counter() - t0

t0 = time.perf_counter()
pcd, _ = pcd.remove_statistical_outlier(nb_neighbors=24, std_ratio=3.0)
if not pcd.has_normals():
    pcd.estimate_normals()
    pcd.orient_normals_consistent_tangent_plane(18)
t["cleanup"] = time.perf_counter() - t0

t0 = time.perf_counter()
mesh, density = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=9)
density = np.asarray(density)
mesh.remove_vertices_by_mask(density < np.quantile(density, 0.01))
t["poisson"] = time.perf_counter() - t0

t0 = time.perf_counter()
mesh = mesh.simplify_quadric_decimation(target_number_of_triangles=faces)
t["decimate"] = time.perf_counter() - t0

t0 = time.perf_counter()
mesh.compute_triangle_normals()
o3d.io.write_triangle_mesh(out, mesh)
t["write"] = time.perf_counter() - t0
print(json.dumps({"timings_s": t, "faces": len(mesh.triangles), "edge_manifold": mesh.is_edge_manifold(allow_boundary_edges=False),
                  "watertight": mesh.is_watertight()}))
