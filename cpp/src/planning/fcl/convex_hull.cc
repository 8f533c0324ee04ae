#include "fcl/convex_hull.h"

#include <Eigen/Geometry>
#include <cstdio>
#include <map>
#include <stdexcept>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace sati::planning::internal {

TriangleMesh ConvexHull(const TriangleMesh& mesh) {
  std::vector<coordT> points;
  points.reserve(mesh.vertices.size() * 3);
  for (const auto& v : mesh.vertices) points.insert(points.end(), {v.x(), v.y(), v.z()});
  qhT qh_storage;
  qhT* qh = &qh_storage;
  QHULL_LIB_CHECK
  qh_zero(qh, stderr);
  char options[] = "qhull Qt";  // triangulated output
  const int code = qh_new_qhull(qh, 3, static_cast<int>(mesh.vertices.size()), points.data(), False,
                                options, nullptr, nullptr);
  TriangleMesh hull;
  if (code == 0) {
    std::map<int, int> index;  // input point id -> hull vertex
    auto vertex_of = [&](vertexT* v) {
      const int id = qh_pointid(qh, v->point);
      auto [it, inserted] = index.emplace(id, static_cast<int>(hull.vertices.size()));
      if (inserted) hull.vertices.push_back(mesh.vertices[id]);
      return it->second;
    };
    facetT* facet;
    FORALLfacets {
      vertexT** vp = reinterpret_cast<vertexT**>(&facet->vertices->e[0].p);
      Eigen::Vector3i tri(vertex_of(vp[0]), vertex_of(vp[1]), vertex_of(vp[2]));
      const Eigen::Vector3d n = (hull.vertices[tri[1]] - hull.vertices[tri[0]])
                                    .cross(hull.vertices[tri[2]] - hull.vertices[tri[0]]);
      const Eigen::Vector3d outward(facet->normal[0], facet->normal[1], facet->normal[2]);
      if (n.dot(outward) < 0) std::swap(tri[1], tri[2]);
      hull.triangles.push_back(tri);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (code != 0 || hull.triangles.empty()) {
    throw std::runtime_error("Qhull could not build a convex hull (code " + std::to_string(code) +
                             ")");
  }
  return hull;
}

}  // namespace sati::planning::internal
