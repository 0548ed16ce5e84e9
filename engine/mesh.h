#pragma once
// Tetrahedral meshes and their view-independent derived structures.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/bounds.h"

namespace vf {

using Tet = std::array<int32_t, 4>;
using TriFace = std::array<int32_t, 3>;  // vertex ids, ascending

// One named per-vertex scalar array.
struct ScalarField {
  std::string name;
  std::vector<float> values;  // one per vertex
};

// A tetrahedral mesh as read from a file. Tet orientation is arbitrary; nothing depends on it.
struct TetMesh {
  std::vector<glm::vec3> positions;
  std::vector<Tet> tets;
  std::vector<ScalarField> fields;  // at least one for rendering

  std::size_t vertexCount() const { return positions.size(); }
  std::size_t tetCount() const { return tets.size(); }
  // The field of that name; an empty name picks the first. Throws DataError naming the field.
  const ScalarField& field(std::string_view name) const;
  std::size_t bytes() const;
};

// Faces, face -> cell and cell -> face incidence, derived once per mesh (by the scene loader).
// Boundary faces have faceCells[f][1] == -1. A face shared by more than two tets is non-manifold:
// it keeps its first two cells and is counted in nonManifoldFaceCount.
struct MeshTopology {
  std::vector<TriFace> faces;                     // unique, sorted lexicographically
  std::vector<std::array<int32_t, 2>> faceCells;  // the one or two tets of each face
  std::vector<std::array<int32_t, 4>> cellFaces;  // the four faces of each tet
  std::size_t boundaryFaceCount = 0;
  std::size_t nonManifoldFaceCount = 0;

  bool isBoundary(int32_t face) const { return faceCells[face][1] < 0; }
  std::size_t bytes() const;
};

// Builds the topology in parallel; deterministic (independent of thread count).
MeshTopology buildTopology(const TetMesh& mesh);

// Signed volume of a tet (positive for a right-handed vertex order).
double signedVolume(const TetMesh& mesh, const Tet& tet);

// The box of the mesh's vertices (default bounds for an empty mesh).
Bounds3 meshBounds(const TetMesh& mesh);

}  // namespace vf
