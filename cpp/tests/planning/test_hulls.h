#pragma once
/* Shared fixture of the planning tests: the convex hulls of the Panda's collision meshes, for
   the tests of what is built on them (sphere models, support walks, inner spheres). */

#include <string>
#include <vector>

#include "fcl/convex_hull.h"
#include "fcl/mesh_loader.h"
#include "test_robot.h"

namespace sati::planning::testing {

struct MeshHull {
  std::string link;           // the link the mesh belongs to
  Eigen::Isometry3d origin;   // the geometry's origin in the link frame
  internal::TriangleMesh hull;
};

/* Every mesh collision geometry of the Panda, hulled (computed once per process). */
inline const std::vector<MeshHull>& PandaMeshHulls() {
  static const std::vector<MeshHull> hulls = [] {
    std::vector<MeshHull> out;
    for (const auto& link : Panda().model->links()) {
      for (const auto& g : link.collision) {
        if (g.type != GeometryType::kMesh) continue;
        out.push_back({link.name, g.origin,
                       internal::ConvexHull(internal::LoadTriangleMesh(g.mesh_path, g.mesh_scale))});
      }
    }
    return out;
  }();
  return hulls;
}

}  // namespace sati::planning::testing
