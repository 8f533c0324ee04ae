#include "fcl/mesh_loader.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

namespace sati::planning::internal {

TriangleMesh LoadTriangleMesh(const std::string& path, const Eigen::Vector3d& scale) {
  Assimp::Importer importer;
  // Drop point and line primitives at import (SortByPType splits them out, RemoveComponent via
  // AI_CONFIG_PP_SBP_REMOVE discards them); the face loop below checks again.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_JoinIdenticalVertices);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw std::runtime_error("cannot read the mesh " + path + ": " + importer.GetErrorString());
  }
  TriangleMesh out;
  std::map<std::tuple<long long, long long, long long>, int> index;
  auto weld = [&](const aiVector3D& v) {
    const Eigen::Vector3d p(v.x * scale.x(), v.y * scale.y(), v.z * scale.z());
    const auto key = std::make_tuple(std::llround(p.x() * 1e9), std::llround(p.y() * 1e9),
                                     std::llround(p.z() * 1e9));
    auto [it, inserted] = index.emplace(key, static_cast<int>(out.vertices.size()));
    if (inserted) out.vertices.push_back(p);
    return it->second;
  };
  // Meshes hang off nodes with transforms; OBJ and STL files use identity nodes, so the node
  // transforms are applied only through the root (as pybullet does).
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) {
        ++out.dropped_primitives;
        continue;
      }
      Eigen::Vector3i tri(weld(mesh->mVertices[face.mIndices[0]]),
                          weld(mesh->mVertices[face.mIndices[1]]),
                          weld(mesh->mVertices[face.mIndices[2]]));
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;  // degenerate
      out.triangles.push_back(tri);
    }
  }
  if (out.triangles.empty()) throw std::runtime_error("the mesh " + path + " has no triangle");
  return out;
}

}  // namespace sati::planning::internal
