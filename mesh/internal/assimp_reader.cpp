// Meshes in formats arthro does not parse itself (DAE, FBX, X, glTF, 3DS), through assimp.
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "common/error.h"
#include "mesh/internal/raw_geometry.h"

#include <filesystem>

namespace arthro::mesh::internal {

namespace {
void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, RawGeometry& raw) {
  const aiMatrix4x4 transform = parent * node->mTransformation;
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
    const auto base = static_cast<std::int32_t>(raw.positions.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D p = transform * mesh->mVertices[v];
      raw.positions.push_back({p.x, p.y, p.z});
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      raw.faces.push_back({base + static_cast<std::int32_t>(face.mIndices[0]), base + static_cast<std::int32_t>(face.mIndices[1]),
                           base + static_cast<std::int32_t>(face.mIndices[2])});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) collect(scene, node->mChildren[c], transform, raw);
}
}  // namespace

RawGeometry read_with_assimp(const std::filesystem::path& path) {
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  if (!scene || !scene->mRootNode)
    throw InputError(path.string(), "", std::string("assimp cannot read it: ") + importer.GetErrorString());
  RawGeometry raw;
  collect(scene, scene->mRootNode, aiMatrix4x4(), raw);
  for (const auto& p : raw.positions)
    for (double c : p)
      if (!std::isfinite(c)) throw InputError(path.string(), "", "mesh has a non-finite coordinate");
  check_face_indices(raw, path.string());
  return raw;
}

}  // namespace arthro::mesh::internal
