#include "sati/planning/scene.h"

#include "fcl/mesh_loader.h"

#include <cmath>
#include <exception>
#include <stdexcept>

namespace sati::planning {
namespace {

void CheckSize(const Eigen::Vector3d& size, const std::string& id) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(size[i]) || size[i] < 0.0) {
      throw std::invalid_argument("box '" + id + "' has a negative or non-finite size");
    }
  }
}

/* A mesh shape's vertices and triangles: from its file when it names one, then checked. */
void ResolveMesh(SceneBox& box) {
  if (!box.mesh_file.empty()) {
    internal::TriangleMesh mesh;
    try {
      mesh = internal::LoadTriangleMesh(box.mesh_file, box.mesh_scale);
    } catch (const std::exception& e) {
      throw std::invalid_argument("mesh '" + box.id + "': " + e.what());
    }
    box.vertices = std::move(mesh.vertices);
    box.triangles = std::move(mesh.triangles);
  }
  const bool convex = box.shape == ShapeType::kConvexMesh;
  if (box.vertices.size() < (convex ? 1u : 3u)) {
    throw std::invalid_argument("mesh '" + box.id + "' has too few vertices");
  }
  if (!convex && box.triangles.empty()) {
    throw std::invalid_argument("mesh '" + box.id + "' has no triangles");
  }
  for (const auto& v : box.vertices) {
    if (!v.allFinite()) throw std::invalid_argument("mesh '" + box.id + "' has a non-finite vertex");
  }
  const int n = static_cast<int>(box.vertices.size());
  for (const auto& t : box.triangles) {
    if ((t.array() < 0).any() || (t.array() >= n).any()) {
      throw std::invalid_argument("mesh '" + box.id + "' has a triangle index outside its " +
                                  std::to_string(n) + " vertices");
    }
  }
}

/* The shape checked, with a mesh file's vertices and triangles loaded. */
SceneBox Validated(const SceneBox& given) {
  SceneBox box = given;
  if (box.shape == ShapeType::kConvexMesh || box.shape == ShapeType::kMesh) ResolveMesh(box);
  CheckSize(box.size, box.id);
  CheckSize(Eigen::Vector3d(box.radius, box.length, 0.0), box.id);
  if (box.shape == ShapeType::kPoints) {
    if (!(box.resolution > 0.0) || !std::isfinite(box.resolution)) {
      throw std::invalid_argument("point cloud '" + box.id + "' needs a resolution > 0");
    }
    for (const auto& p : box.points) {
      if (!p.allFinite()) {
        throw std::invalid_argument("point cloud '" + box.id + "' has a non-finite point");
      }
    }
  }
  return box;
}

}  // namespace

void Scene::Upsert(const SceneBox& given) {
  SceneBox box = Validated(given);
  attached_.erase(box.id);
  boxes_[box.id] = box;
  ++revision_;
}

bool Scene::Remove(const std::string& id) {
  const bool removed = boxes_.erase(id) + attached_.erase(id) > 0;
  if (removed) ++revision_;
  return removed;
}

void Scene::Attach(const AttachedBox& given) {
  AttachedBox box = given;
  box.shape.id = box.id;
  if (box.shape.shape == ShapeType::kPoints) {
    throw std::invalid_argument("'" + box.id + "' is a point cloud, which cannot be attached");
  }
  box.shape = Validated(box.shape);
  boxes_.erase(box.id);
  attached_[box.id] = box;
  ++revision_;
}

bool Scene::Detach(const std::string& id, const Eigen::Isometry3d& world_pose) {
  auto it = attached_.find(id);
  if (it == attached_.end()) return false;
  SceneBox box = it->second.shape;
  box.pose = world_pose;
  attached_.erase(it);
  boxes_[id] = box;
  ++revision_;
  return true;
}

void Scene::Clear() {
  boxes_.clear();
  attached_.clear();
  ++revision_;
}

void Scene::set_padding(double padding) {
  if (!std::isfinite(padding) || padding < 0.0) {
    throw std::invalid_argument("padding must be a finite distance >= 0 m");
  }
  padding_ = padding;
  ++revision_;
}

}  // namespace sati::planning
