#pragma once
// The k-DOP trees of a part (hc::PartModelTrees) as one blob for the part_trees table, a cache
// beside the mesh: the mesh's hash says which mesh they were built from. Layout (native byte
// order, as the mesh blobs): "HCKT", u32 blob version, u32 PartModelTrees::version, then for the
// triangle tree and the point tree: u32 KdopTree::Data::version, i32 k, four u64 element counts
// (nodes, slabs, prims, normalSlabs), then the four arrays.
#include "model/collision/part_model.h"
#include <string>
#include <vector>

namespace hc {

constexpr uint32_t kTreeBlobVersion = 1;

std::vector<unsigned char> encodeTrees(const PartModelTrees& trees);
// Decodes and checks the framing (magic, versions, counts against the blob's size); the
// contents are checked by PartModel::fromTrees. Throws InputError(what, problem).
PartModelTrees decodeTrees(const void* data, size_t bytes, const std::string& what);

// Hash of a mesh's stored bytes (counts, vertices, triangles): FNV-1a over 64-bit words, as
// "fnv1a64w:<16 hex>". Keys the tree cache to the mesh.
std::string meshContentHash(const TriMesh& mesh);

} // namespace hc
