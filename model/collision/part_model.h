#pragma once
// A part (or fixture) ready for queries: the welded mesh with its point and triangle k-DOP trees.
// Immutable once built; every const member is safe to call from several threads at once.
#include "model/collision/kdop_tree.h"
#include "model/geom/tri_mesh.h"
#include <memory>
#include <string>

namespace hc {

struct PartModelOptions {
  int k = 26;               // k-DOP directions: 6, 14, 18 or 26
  bool buildPointTree = true;
};

struct ClosestPoint {
  double distance = kInf;
  Vec3 point = Vec3::Zero();  // closest point on the mesh
  int32_t triangle = -1;
};

// A built model's k-DOP trees as plain arrays, to store beside the mesh and rebuild from without
// recomputation (PartModel::fromTrees). version covers this struct's layout.
struct PartModelTrees {
  static constexpr uint32_t kVersion = 1;
  uint32_t version = kVersion;
  KdopTree::Data triangles;
  KdopTree::Data points; // empty arrays when the model has no point tree
};

namespace detail {
struct PointLayout; // the point tree laid out for the point query (collision_internal.h)
}

class PartModel {
public:
  static std::shared_ptr<const PartModel> build(TriMesh mesh, const PartModelOptions& options = {});
  // The model from a mesh and trees exported from a model of the same mesh. Checks the mesh as
  // build() does and the trees as KdopTree::fromData does (InputError naming `what` on the first
  // problem); it cannot tell trees of another mesh with the same counts, so the caller keys them
  // by the mesh's content.
  static std::shared_ptr<const PartModel> fromTrees(TriMesh mesh, PartModelTrees trees,
                                                    const std::string& what = "part trees");
  PartModelTrees exportTrees() const;

  const TriMesh& mesh() const { return m_mesh; }
  const std::vector<Vec3>& faceNormals() const { return m_faceNormals; }
  const std::vector<Vec3>& vertexNormals() const { return m_vertexNormals; }
  const KdopTree& triangleTree() const { return m_triangleTree; }
  const KdopTree& pointTree() const { return m_pointTree; }
  const detail::PointLayout& pointLayout() const { return *m_pointLayout; }
  const Box3& bounds() const { return m_bounds; }

  // Appends to out the triangles whose bounding volume meets the ball (centre, radius).
  // Does not allocate when out has the capacity.
  void trianglesNear(const Vec3& centre, double radius, std::vector<uint32_t>& out) const;

  // The closest point of the mesh to q, searched within maxDistance (distance = kInf if none).
  ClosestPoint closestPoint(const Vec3& q, double maxDistance = kInf) const;

  PartModel(TriMesh mesh, const PartModelOptions& options); // use build()
  PartModel(TriMesh mesh, PartModelTrees trees, const std::string& what); // use fromTrees()

private:
  void checkMeshAndDerive();
  void layOutPoints();
  TriMesh m_mesh;
  std::vector<Vec3> m_faceNormals;
  std::vector<Vec3> m_vertexNormals;
  KdopTree m_triangleTree;
  KdopTree m_pointTree;
  std::shared_ptr<const detail::PointLayout> m_pointLayout; // never null after construction
  Box3 m_bounds;
};

using PartModelPtr = std::shared_ptr<const PartModel>;

} // namespace hc
