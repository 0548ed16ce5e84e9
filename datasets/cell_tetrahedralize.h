#pragma once
// Private to datasets/: VTK volumetric cells (tetra, voxel, hexahedron, wedge, pyramid) as
// tetrahedra. Every quadrilateral face is split on the diagonal through its smallest global vertex
// id, a rule that depends on the face alone, so neighbouring cells that share a face split it the
// same way and the result conforms (Dompierre et al., "How to subdivide pyramids, prisms and
// hexahedra into tetrahedra", 1999).
#include <cstdint>
#include <string>
#include <vector>

#include "engine/mesh.h"

namespace vf::detail {

inline constexpr int kVtkTetra = 10;
inline constexpr int kVtkVoxel = 11;
inline constexpr int kVtkHexahedron = 12;
inline constexpr int kVtkWedge = 13;
inline constexpr int kVtkPyramid = 14;

// "VTK_TRIANGLE (5)" for the cell types VTK defines, "unknown VTK cell type 99" otherwise.
std::string vtkCellTypeName(long long type);

// Points of a cell type this reader turns into tets (4, 8, 8, 6, 5), or 0 when it cannot.
int tetrahedralizedPointCount(long long type);

// "cell type VTK_TRIANGLE (5) is not supported: ..." for a type with no point count above.
std::string unsupportedCellMessage(long long type);

// "cell 7 (VTK_WEDGE (13)) has 5 points, expected 6": a cell whose point count its type refuses.
std::string cellPointCountMessage(std::size_t cell, long long type, long long points, int needed);

// "cell 7: point index 12 is out of range [0, 10)".
std::string pointIndexMessage(std::size_t cell, long long index, long long pointCount);

// Appends the tets of one cell given its `tetrahedralizedPointCount(type)` global vertex ids in
// VTK order. Degenerate cells (repeated ids) give degenerate tets, never an error.
void appendCellTets(long long type, const int32_t* ids, std::vector<Tet>& out);

}  // namespace vf::detail
