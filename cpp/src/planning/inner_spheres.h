#pragma once
/* internal: spheres inside a body's shape, the collision checker's cheap proof of a collision.

   The covering spheres (sphere_model.h) prove that two bodies are apart; spheres inside the
   shapes prove the opposite: when a sphere inside one body overlaps a sphere inside the other
   (or the other's exact shape), the bodies collide, and the exact check is not needed. Most
   colliding states a planner samples are deep in an obstacle, where this is the whole test. */

#include <Eigen/Geometry>
#include <vector>

#include "fcl/mesh_loader.h"
#include "sati/planning/scene.h"
#include "sphere_model.h"

namespace sati::planning::internal {

/* Spheres about the given centres that lie inside the convex polytope whose boundary is hull
   (a convex hull's triangles, any orientation), each as large as the polytope allows at its
   centre; centres outside it, or whose sphere would be smaller than min_radius, are dropped. */
std::vector<Sphere> InsideHull(const TriangleMesh& hull,
                               const std::vector<Eigen::Vector3d>& centres, double min_radius);

/* The same for a shape with a closed-form distance (box, sphere, cylinder, capsule; its pose
   applied, centres in the same frame); none for the others. */
std::vector<Sphere> InsideShape(const SceneBox& shape,
                                const std::vector<Eigen::Vector3d>& centres, double min_radius);

/* The centres of spheres, for the functions above (a body's covering spheres' centres are
   spread along its length). */
std::vector<Eigen::Vector3d> Centres(const std::vector<Sphere>& spheres);

}  // namespace sati::planning::internal
