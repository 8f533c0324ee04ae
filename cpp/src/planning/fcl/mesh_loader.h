#pragma once
/// \file
/// Internal: reads a collision mesh with assimp as a welded triangle list.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace sati::planning::internal {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  int dropped_primitives = 0;  ///< points and lines (e.g. the `l a b` elements of link6.obj)
};

/// Loads every mesh of a file into one triangle list, scaled, with coincident vertices merged
/// (within 1e-9 m) so that convex shapes get a connected vertex graph.
/// Non-triangle primitives (points, lines) are dropped: assimp would otherwise return the
/// `l` elements of an OBJ as two-vertex faces.
/// \throws std::runtime_error naming the file if assimp cannot read it or it has no triangle.
TriangleMesh LoadTriangleMesh(const std::string& path, const Eigen::Vector3d& scale);

}  // namespace sati::planning::internal
