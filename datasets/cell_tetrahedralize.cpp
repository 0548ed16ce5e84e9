#include "datasets/cell_tetrahedralize.h"

#include <array>
#include <utility>

namespace vf::detail {
namespace {

const char* knownCellTypeName(long long type) {
  switch (type) {
    case 0:
      return "VTK_EMPTY_CELL";
    case 1:
      return "VTK_VERTEX";
    case 2:
      return "VTK_POLY_VERTEX";
    case 3:
      return "VTK_LINE";
    case 4:
      return "VTK_POLY_LINE";
    case 5:
      return "VTK_TRIANGLE";
    case 6:
      return "VTK_TRIANGLE_STRIP";
    case 7:
      return "VTK_POLYGON";
    case 8:
      return "VTK_PIXEL";
    case 9:
      return "VTK_QUAD";
    case 10:
      return "VTK_TETRA";
    case 11:
      return "VTK_VOXEL";
    case 12:
      return "VTK_HEXAHEDRON";
    case 13:
      return "VTK_WEDGE";
    case 14:
      return "VTK_PYRAMID";
    case 15:
      return "VTK_PENTAGONAL_PRISM";
    case 16:
      return "VTK_HEXAGONAL_PRISM";
    case 21:
      return "VTK_QUADRATIC_EDGE";
    case 22:
      return "VTK_QUADRATIC_TRIANGLE";
    case 23:
      return "VTK_QUADRATIC_QUAD";
    case 24:
      return "VTK_QUADRATIC_TETRA";
    case 25:
      return "VTK_QUADRATIC_HEXAHEDRON";
    case 26:
      return "VTK_QUADRATIC_WEDGE";
    case 27:
      return "VTK_QUADRATIC_PYRAMID";
    case 28:
      return "VTK_BIQUADRATIC_QUAD";
    case 29:
      return "VTK_TRIQUADRATIC_HEXAHEDRON";
    case 30:
      return "VTK_QUADRATIC_LINEAR_QUAD";
    case 31:
      return "VTK_QUADRATIC_LINEAR_WEDGE";
    case 32:
      return "VTK_BIQUADRATIC_QUADRATIC_WEDGE";
    case 33:
      return "VTK_BIQUADRATIC_QUADRATIC_HEXAHEDRON";
    case 34:
      return "VTK_BIQUADRATIC_TRIANGLE";
    case 35:
      return "VTK_CUBIC_LINE";
    case 36:
      return "VTK_QUADRATIC_POLYGON";
    case 37:
      return "VTK_TRIQUADRATIC_PYRAMID";
    case 41:
      return "VTK_CONVEX_POINT_SET";
    case 42:
      return "VTK_POLYHEDRON";
    case 68:
      return "VTK_LAGRANGE_CURVE";
    case 69:
      return "VTK_LAGRANGE_TRIANGLE";
    case 70:
      return "VTK_LAGRANGE_QUADRILATERAL";
    case 71:
      return "VTK_LAGRANGE_TETRAHEDRON";
    case 72:
      return "VTK_LAGRANGE_HEXAHEDRON";
    case 73:
      return "VTK_LAGRANGE_WEDGE";
    case 74:
      return "VTK_LAGRANGE_PYRAMID";
    case 75:
      return "VTK_BEZIER_CURVE";
    case 76:
      return "VTK_BEZIER_TRIANGLE";
    case 77:
      return "VTK_BEZIER_QUADRILATERAL";
    case 78:
      return "VTK_BEZIER_TETRAHEDRON";
    case 79:
      return "VTK_BEZIER_HEXAHEDRON";
    case 80:
      return "VTK_BEZIER_WEDGE";
    case 81:
      return "VTK_BEZIER_PYRAMID";
    default:
      return nullptr;
  }
}

// Hexahedron corners in VTK order as (x, y, z) bits: bottom 0 1 2 3, top 4 5 6 7 above them.
constexpr std::array<std::array<int, 3>, 8> kHexCorner = {
    {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}};

int hexIndex(int x, int y, int z) {
  for (int i = 0; i < 8; ++i) {
    if (kHexCorner[i][0] == x && kHexCorner[i][1] == y && kHexCorner[i][2] == z) return i;
  }
  return 0;
}

// True when the quad a-b-c-d (in cyclic order) is split on the diagonal a-c, i.e. when the
// smallest of its ids is a or c. Ties (degenerate cells) fall to the first position.
bool splitsThrough(int32_t a, int32_t b, int32_t c, int32_t d) {
  const int32_t ac = a < c ? a : c;
  const int32_t bd = b < d ? b : d;
  return ac <= bd;
}

void appendTet(std::vector<Tet>& out, const int32_t* v, int a, int b, int c, int d) {
  out.push_back({v[a], v[b], v[c], v[d]});
}

void appendPyramid(const int32_t* v, std::vector<Tet>& out) {
  if (splitsThrough(v[0], v[1], v[2], v[3])) {
    appendTet(out, v, 0, 1, 2, 4);
    appendTet(out, v, 0, 2, 3, 4);
  } else {
    appendTet(out, v, 0, 1, 3, 4);
    appendTet(out, v, 1, 2, 3, 4);
  }
}

void appendWedge(const int32_t* ids, std::vector<Tet>& out) {
  // Relabellings of the wedge (bottom triangle 0 1 2, top 3 4 5 with 3 above 0) that bring each
  // vertex to position 0: the triangle rotations, and those with top and bottom swapped.
  constexpr std::array<std::array<int, 6>, 6> kToFront = {{{0, 1, 2, 3, 4, 5},
                                                           {1, 2, 0, 4, 5, 3},
                                                           {2, 0, 1, 5, 3, 4},
                                                           {3, 4, 5, 0, 1, 2},
                                                           {4, 5, 3, 1, 2, 0},
                                                           {5, 3, 4, 2, 0, 1}}};
  int smallest = 0;
  for (int i = 1; i < 6; ++i) {
    if (ids[i] < ids[smallest]) smallest = i;
  }
  int32_t v[6];
  for (int i = 0; i < 6; ++i) v[i] = ids[kToFront[smallest][i]];
  // Vertex 0 is the smallest, so the quads 0-1-4-3 and 2-0-3-5 split through it: the top
  // triangle with apex 0 is one tet, and the pyramid 1-2-5-4 with apex 0 splits on its own base.
  appendTet(out, v, 0, 3, 4, 5);
  const int32_t pyramid[5] = {v[1], v[2], v[5], v[4], v[0]};
  appendPyramid(pyramid, out);
}

void appendHexahedron(const int32_t* ids, std::vector<Tet>& out) {
  int smallest = 0;
  for (int i = 1; i < 8; ++i) {
    if (ids[i] < ids[smallest]) smallest = i;
  }
  // Reflect so that the smallest id sits at corner 0; the three faces through corner 0 then split
  // through it, and only the three faces through the opposite corner 6 vary.
  int32_t v[8];
  const auto& m = kHexCorner[static_cast<std::size_t>(smallest)];
  for (int i = 0; i < 8; ++i) {
    const auto& c = kHexCorner[static_cast<std::size_t>(i)];
    v[i] = ids[hexIndex(c[0] ^ m[0], c[1] ^ m[1], c[2] ^ m[2])];
  }
  // Whether the top (4 5 6 7), right (1 2 6 5) and back (3 2 6 7) faces split through corner 6.
  const auto through6 = [&v](std::array<bool, 3>& flags) {
    flags[0] = splitsThrough(v[6], v[7], v[4], v[5]);
    flags[1] = splitsThrough(v[6], v[5], v[1], v[2]);
    flags[2] = splitsThrough(v[6], v[2], v[3], v[7]);
    return flags[0] + flags[1] + flags[2];
  };
  std::array<bool, 3> flags{};
  const int count = through6(flags);
  // The rotation by 120 degrees about the 0-6 diagonal maps the top face to the right, the right
  // to the back and the back to the top; rotate until the case is in the canonical position.
  const auto rotate = [&v]() {
    int32_t r[8];
    for (int i = 0; i < 8; ++i) {
      const auto& c = kHexCorner[static_cast<std::size_t>(i)];
      r[i] = v[hexIndex(c[1], c[2], c[0])];
    }
    std::copy(r, r + 8, v);
  };
  const auto canonical = [&]() {
    if (count == 1) return flags[0];
    if (count == 2) return !flags[2];
    return true;
  };
  for (int turn = 0; turn < 3 && !canonical(); ++turn) {
    rotate();
    through6(flags);
  }
  // The tets of each case (by how many of those faces split through 6), as corner indices;
  // case 0 has five tets, the others six.
  using Split = std::array<std::array<int, 4>, 6>;
  static constexpr std::array<Split, 4> kSplits = {{
      // no diagonal through 6: a central tet and four corner tets
      {{{0, 2, 5, 7}, {1, 0, 2, 5}, {3, 0, 2, 7}, {4, 0, 5, 7}, {6, 2, 5, 7}, {-1, 0, 0, 0}}},
      // top through 6: two prisms on the plane 0-2-6-4, each split about the diagonal 0-6
      {{{0, 1, 2, 5}, {0, 2, 6, 5}, {0, 6, 4, 5}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 6, 4, 7}}},
      // top and right through 6
      {{{0, 4, 5, 6}, {0, 1, 2, 6}, {0, 1, 6, 5}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 6, 4, 7}}},
      // all three through 6: six tets around the diagonal 0-6
      {{{0, 6, 1, 2}, {0, 6, 2, 3}, {0, 6, 3, 7}, {0, 6, 7, 4}, {0, 6, 4, 5}, {0, 6, 5, 1}}},
  }};
  for (const auto& tet : kSplits[static_cast<std::size_t>(count)]) {
    if (tet[0] >= 0) appendTet(out, v, tet[0], tet[1], tet[2], tet[3]);
  }
}

}  // namespace

std::string vtkCellTypeName(long long type) {
  if (const char* name = knownCellTypeName(type)) {
    return std::string(name) + " (" + std::to_string(type) + ")";
  }
  return "unknown VTK cell type " + std::to_string(type);
}

int tetrahedralizedPointCount(long long type) {
  switch (type) {
    case kVtkTetra:
      return 4;
    case kVtkVoxel:
      return 8;
    case kVtkHexahedron:
      return 8;
    case kVtkWedge:
      return 6;
    case kVtkPyramid:
      return 5;
    default:
      return 0;
  }
}

std::string cellPointCountMessage(std::size_t cell, long long type, long long points, int needed) {
  return "cell " + std::to_string(cell) + " (" + vtkCellTypeName(type) + ") has " +
         std::to_string(points) + " points, expected " + std::to_string(needed);
}

std::string pointIndexMessage(std::size_t cell, long long index, long long pointCount) {
  return "cell " + std::to_string(cell) + ": point index " + std::to_string(index) +
         " is out of range [0, " + std::to_string(pointCount) + ")";
}

std::string unsupportedCellMessage(long long type) {
  return "cell type " + vtkCellTypeName(type) +
         " is not supported (only VTK_TETRA, VTK_VOXEL, VTK_HEXAHEDRON, VTK_WEDGE and "
         "VTK_PYRAMID cells can be turned into tetrahedra)";
}

void appendCellTets(long long type, const int32_t* ids, std::vector<Tet>& out) {
  switch (type) {
    case kVtkTetra:
      out.push_back({ids[0], ids[1], ids[2], ids[3]});
      return;
    case kVtkVoxel: {
      // A voxel numbers its corners x fastest; as a hexahedron, 2-3 and 6-7 swap.
      const int32_t hex[8] = {ids[0], ids[1], ids[3], ids[2], ids[4], ids[5], ids[7], ids[6]};
      appendHexahedron(hex, out);
      return;
    }
    case kVtkHexahedron:
      appendHexahedron(ids, out);
      return;
    case kVtkWedge:
      appendWedge(ids, out);
      return;
    case kVtkPyramid:
      appendPyramid(ids, out);
      return;
    default:
      return;
  }
}

}  // namespace vf::detail
