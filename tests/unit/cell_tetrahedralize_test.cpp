// Every vertex numbering of a hexahedron, voxel, wedge and pyramid splits into tets that fill the
// cell exactly and whose boundary splits each quadrilateral face on the diagonal through its
// smallest vertex id, the rule that makes neighbouring cells conform.
#include <algorithm>
#include <array>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/cell_tetrahedralize.h"

namespace vf::detail {
namespace {

// Volumes here are sums of a few exact multiples of 1/6 in double.
constexpr double kVolumeTolerance = 1e-12;

// A triangle of a cell with at most 8 vertices (ids 0..7) as the bit set of its ids.
int faceKey(int32_t a, int32_t b, int32_t c) {
  return (1 << a) | (1 << b) | (1 << c);
}

struct CellShape {
  int type;
  std::vector<glm::dvec3> corners;      // reference positions in VTK order
  std::vector<std::vector<int>> faces;  // cyclic corner lists (3 or 4 corners)
  double volume;
};

CellShape hexShape(int type) {
  CellShape s{
      type,
      {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}},
      {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}},
      1.0};
  if (type == kVtkVoxel) {
    s.corners = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                 {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
    s.faces = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {1, 3, 7, 5}, {3, 2, 6, 7}, {2, 0, 4, 6}};
  }
  return s;
}

CellShape wedgeShape() {
  return {kVtkWedge,
          {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}},
          {{0, 1, 2}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}},
          0.5};
}

CellShape pyramidShape() {
  return {kVtkPyramid,
          {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}},
          {{0, 1, 2, 3}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}},
          1.0 / 3.0};
}

// Checks one numbering: ids[corner] is the global id given to that corner.
void checkNumbering(const CellShape& shape, const std::vector<int32_t>& ids) {
  std::vector<Tet> tets;
  appendCellTets(shape.type, ids.data(), tets);
  std::vector<glm::dvec3> position(ids.size());
  for (std::size_t c = 0; c < ids.size(); ++c)
    position[static_cast<std::size_t>(ids[c])] = shape.corners[c];

  double total = 0.0;
  std::array<int, 256> uses{};
  for (const Tet& t : tets) {
    const glm::dvec3 a = position[t[0]], b = position[t[1]], c = position[t[2]], d = position[t[3]];
    const double volume = std::abs(glm::dot(b - a, glm::cross(c - a, d - a))) / 6.0;
    ASSERT_GT(volume, kVolumeTolerance) << "degenerate tet";
    total += volume;
    ++uses[faceKey(t[0], t[1], t[2])];
    ++uses[faceKey(t[0], t[1], t[3])];
    ++uses[faceKey(t[0], t[2], t[3])];
    ++uses[faceKey(t[1], t[2], t[3])];
  }
  ASSERT_NEAR(total, shape.volume, kVolumeTolerance);

  std::array<bool, 256> boundary{};
  for (const auto& f : shape.faces) {
    const auto g = [&](int i) {
      return ids[static_cast<std::size_t>(f[static_cast<std::size_t>(i)])];
    };
    if (f.size() == 3) {
      boundary[faceKey(g(0), g(1), g(2))] = true;
      continue;
    }
    const bool through02 = std::min(g(0), g(2)) < std::min(g(1), g(3));
    if (through02) {
      boundary[faceKey(g(0), g(1), g(2))] = true;
      boundary[faceKey(g(0), g(2), g(3))] = true;
    } else {
      boundary[faceKey(g(0), g(1), g(3))] = true;
      boundary[faceKey(g(1), g(2), g(3))] = true;
    }
  }
  for (int key = 0; key < 256; ++key) {
    if (boundary[key]) {
      ASSERT_EQ(uses[key], 1) << "boundary triangle " << key << " not used exactly once";
    } else {
      ASSERT_TRUE(uses[key] == 0 || uses[key] == 2)
          << "interior triangle " << key << " not shared by exactly two tets";
    }
  }
}

void checkAllNumberings(const CellShape& shape) {
  std::vector<int32_t> ids(shape.corners.size());
  std::iota(ids.begin(), ids.end(), 0);
  int numberings = 0;
  do {
    checkNumbering(shape, ids);
    if (::testing::Test::HasFatalFailure()) {
      std::string order;
      for (int32_t id : ids) order += std::to_string(id) + " ";
      FAIL() << "type " << shape.type << ", ids " << order;
    }
    ++numberings;
  } while (std::next_permutation(ids.begin(), ids.end()));
  EXPECT_GT(numberings, 0);
}

TEST(CellTetrahedralize, HexahedronEveryNumbering) {
  checkAllNumberings(hexShape(kVtkHexahedron));
}
TEST(CellTetrahedralize, VoxelEveryNumbering) {
  checkAllNumberings(hexShape(kVtkVoxel));
}
TEST(CellTetrahedralize, WedgeEveryNumbering) {
  checkAllNumberings(wedgeShape());
}
TEST(CellTetrahedralize, PyramidEveryNumbering) {
  checkAllNumberings(pyramidShape());
}

TEST(CellTetrahedralize, TetraIsKept) {
  const int32_t ids[4] = {7, 3, 9, 1};
  std::vector<Tet> tets;
  appendCellTets(kVtkTetra, ids, tets);
  ASSERT_EQ(tets.size(), 1u);
  EXPECT_EQ(tets[0], (Tet{7, 3, 9, 1}));
}

TEST(CellTetrahedralize, NamesRefusedTypes) {
  EXPECT_EQ(tetrahedralizedPointCount(5), 0);
  EXPECT_NE(unsupportedCellMessage(5).find("VTK_TRIANGLE (5)"), std::string::npos);
  EXPECT_NE(unsupportedCellMessage(42).find("VTK_POLYHEDRON"), std::string::npos);
  EXPECT_NE(unsupportedCellMessage(200).find("unknown VTK cell type 200"), std::string::npos);
  EXPECT_EQ(tetrahedralizedPointCount(kVtkPyramid), 5);
}

}  // namespace
}  // namespace vf::detail
