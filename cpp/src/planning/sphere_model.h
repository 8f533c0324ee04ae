#pragma once
/* internal: conservative sphere models of collision geometry, the planner's fast first test.

   A body's spheres contain its geometry (every point of the geometry lies in at least one
   sphere), so a body whose spheres are all clear of an obstacle is clear of it too; only a
   pair whose spheres touch goes on to the exact check (FCL). The spheres never decide that a
   state collides. */

#include <Eigen/Geometry>
#include <vector>

#include "fcl/mesh_loader.h"
#include "sati/planning/scene.h"

namespace sati::planning::internal {

struct Sphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/* Spheres containing the convex hull of vertices, given the hull's edges (index pairs; every
   edge of the polytope must be among them, extra ones are harmless). The hull is cut into
   slabs across its longest principal axis, each about half the hull's width long (at most
   max_spheres); each slab's piece of the hull gets the smallest sphere about its box centre
   that holds the piece's vertices (hull vertices inside the slab and the points where hull
   edges cross the slab's faces). A convex piece lies inside any sphere holding its vertices. */
std::vector<Sphere> CoverConvex(const std::vector<Eigen::Vector3d>& vertices,
                                const std::vector<std::pair<int, int>>& edges,
                                int max_spheres = 24);

/* Spheres containing the convex hull of a triangle mesh that is its own hull (its triangles'
   edges are the hull's edges): CoverConvex over the triangle edges. */
std::vector<Sphere> CoverHull(const TriangleMesh& hull, int max_spheres = 24);

/* One sphere containing every vertex (about the centre of their bounding box): the fallback
   for flat or tiny meshes whose hull is not available. */
std::vector<Sphere> CoverPoints(const std::vector<Eigen::Vector3d>& vertices);

/* Spheres containing a box of full edge lengths size centred at the origin. */
std::vector<Sphere> CoverBox(const Eigen::Vector3d& size, int max_spheres = 24);

/* Spheres containing a cylinder (axis z) of radius r and full length, centred at the origin
   (through a circumscribed 16-sided prism). */
std::vector<Sphere> CoverCylinder(double radius, double length, int max_spheres = 24);

/* One sphere holding every sphere of spheres (about the centre of their bounding box). */
Sphere Enclosing(const std::vector<Sphere>& spheres);

/* Spheres containing a scene shape (any but a point cloud), in the shape's own frame (its pose
   not applied). */
std::vector<Sphere> CoverShape(const SceneBox& shape);

/* The spheres moved by pose. */
std::vector<Sphere> Transformed(const std::vector<Sphere>& spheres, const Eigen::Isometry3d& pose);

}  // namespace sati::planning::internal
