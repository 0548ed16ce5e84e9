#include "engine/mesh.h"

#include <glm/geometric.hpp>

#include "engine/error.h"

namespace vf {

const ScalarField& TetMesh::field(std::string_view name) const {
  if (fields.empty()) throw DataError("mesh has no scalar field");
  if (name.empty()) return fields.front();
  std::string names;
  for (const auto& f : fields) {
    if (f.name == name) return f;
    names += (names.empty() ? "" : ", ") + f.name;
  }
  throw DataError("key 'field': no field named '" + std::string(name) + "' (have: " + names + ")");
}

std::size_t TetMesh::bytes() const {
  std::size_t total = positions.size() * sizeof(glm::vec3) + tets.size() * sizeof(Tet);
  for (const auto& f : fields) total += f.values.size() * sizeof(float);
  return total;
}

std::size_t MeshTopology::bytes() const {
  return faces.size() * sizeof(TriFace) + faceCells.size() * sizeof(faceCells[0]) +
         cellFaces.size() * sizeof(cellFaces[0]);
}

double signedVolume(const TetMesh& mesh, const Tet& tet) {
  const glm::dvec3 a = mesh.positions[tet[0]];
  const glm::dvec3 b = mesh.positions[tet[1]];
  const glm::dvec3 c = mesh.positions[tet[2]];
  const glm::dvec3 d = mesh.positions[tet[3]];
  return glm::dot(b - a, glm::cross(c - a, d - a)) / 6.0;
}

Bounds3 meshBounds(const TetMesh& mesh) {
  Bounds3 b;
  if (mesh.positions.empty()) return b;
  b.lo = b.hi = glm::dvec3(mesh.positions.front());
  for (const auto& p : mesh.positions) {
    b.lo = glm::min(b.lo, glm::dvec3(p));
    b.hi = glm::max(b.hi, glm::dvec3(p));
  }
  return b;
}

}  // namespace vf
