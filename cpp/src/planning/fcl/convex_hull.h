#pragma once
/// \file
/// Internal: the convex hull of a mesh's vertices (Qhull), as outward-oriented triangles.

#include "fcl/mesh_loader.h"

namespace sati::planning::internal {

/// The convex hull of mesh.vertices: only hull vertices kept, triangles counter-clockwise seen
/// from outside, so fcl::Convex can walk the vertex graph for its support function instead of
/// scanning every vertex.
/// \throws std::runtime_error if Qhull fails (fewer than 4 points, all coplanar).
TriangleMesh ConvexHull(const TriangleMesh& mesh);

}  // namespace sati::planning::internal
