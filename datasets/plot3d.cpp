// NASA PLOT3D single-block grids (big-endian int32 dims and float32 arrays, no Fortran record
// markers; the xyz file may end with an int32 IBLANK array) with their q solution files, turned
// into a conforming tetrahedral mesh.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "datasets/mesh_io.h"
#include "datasets/reader_support.h"
#include "datasets/volume_decode.h"
#include "engine/error.h"

namespace vf {
namespace {

constexpr double kGamma = 1.4;  // ratio of specific heats of air, as in VTK's PLOT3D reader
constexpr std::size_t kDimsBytes = 12;
constexpr std::size_t kQHeaderBytes = 16;  // fsmach, alpha, re, time

constexpr std::array<const char*, 7> kFieldNames = {"density",   "velocity_magnitude", "pressure",
                                                    "energy",    "momentum_x",         "momentum_y",
                                                    "momentum_z"};

// Five tets per hex over its corners numbered di + 2 dj + 4 dk. The even split has the tet of the
// corners 0, 3, 5, 6 in the middle, the odd one that of 1, 2, 4, 7. Every face diagonal of either
// joins two corners whose global (i + j + k) is even when the split follows the cell's parity, so
// neighbouring cells cut their shared face the same way.
constexpr std::array<std::array<int, 4>, 5> kEvenSplit = {
    {{0, 3, 5, 6}, {1, 0, 3, 5}, {2, 0, 3, 6}, {4, 0, 5, 6}, {7, 3, 5, 6}}};
constexpr std::array<std::array<int, 4>, 5> kOddSplit = {
    {{1, 2, 4, 7}, {0, 1, 2, 4}, {3, 1, 2, 7}, {5, 1, 4, 7}, {6, 2, 4, 7}}};

int32_t loadInt32(const unsigned char* bytes) {
  int32_t value = 0;
  detail::decodeIntegers(bytes, 1, detail::SampleType::I32, true, &value);
  return value;
}

// Files written with Fortran record markers start with the record length of the dims, 12.
std::string recordMarkerHint(const detail::FileBuffer& file) {
  if (loadInt32(file.bytes()) != 12) return {};
  return " (the file may have Fortran record markers, which are not supported)";
}

std::array<long long, 3> readDims(const detail::FileBuffer& file, const std::string& name) {
  if (file.size() < kDimsBytes) {
    throwAtOffset(
        name, 0,
        "the file has " + std::to_string(file.size()) + " bytes, too few for the grid dimensions");
  }
  std::array<long long, 3> dims{};
  for (int axis = 0; axis < 3; ++axis) {
    dims[axis] = loadInt32(file.bytes() + 4 * axis);
    if (dims[axis] < 2) {
      throwAtOffset(name, 4 * axis,
                    "grid size " + std::to_string(dims[axis]) + " on axis " + std::to_string(axis) +
                        "; a single-block big-endian grid needs at least 2 points per axis" +
                        recordMarkerHint(file));
    }
  }
  return dims;
}

}  // namespace

TetMesh readPlot3dMesh(const std::filesystem::path& xyz, const std::filesystem::path& q,
                       const std::string& field) {
  const std::string chosen = field.empty() ? "density" : field;
  int chosenIndex = -1;
  std::string known;
  for (std::size_t f = 0; f < kFieldNames.size(); ++f) {
    if (chosen == kFieldNames[f]) chosenIndex = static_cast<int>(f);
    known += std::string(f == 0 ? "" : ", ") + kFieldNames[f];
  }
  if (chosenIndex < 0) {
    throw UsageError("unknown PLOT3D field '" + chosen + "' (expected one of " + known + ")");
  }

  const std::string xyzName = xyz.string();
  const detail::FileBuffer grid(xyz);
  const std::array<long long, 3> dims = readDims(grid, xyzName);
  // Each size is below 2^31, so the product of two fits in 64 bits; the third is checked by
  // division so that nothing overflows before the sizes are compared with the file.
  const long long available = static_cast<long long>(grid.size() - kDimsBytes) / 12;
  if (dims[0] * dims[1] > available || dims[2] > available / (dims[0] * dims[1])) {
    throwAtOffset(xyzName, 0,
                  "grid " + std::to_string(dims[0]) + " x " + std::to_string(dims[1]) + " x " +
                      std::to_string(dims[2]) + " needs more than the " +
                      std::to_string(grid.size()) +
                      " bytes of the file (expected big-endian float32 x, y, z arrays)" +
                      recordMarkerHint(grid));
  }
  const auto n = static_cast<std::size_t>(dims[0] * dims[1] * dims[2]);
  const long long cellCount = (dims[0] - 1) * (dims[1] - 1) * (dims[2] - 1);
  if (cellCount * 5 > std::numeric_limits<int32_t>::max()) {
    throwAtOffset(xyzName, 0, "the grid has too many cells for 32-bit tetrahedron ids");
  }
  const bool hasIblank = grid.size() >= kDimsBytes + 16 * n;

  const std::string qName = q.string();
  const detail::FileBuffer solution(q);
  const std::array<long long, 3> qDims = readDims(solution, qName);
  for (int axis = 0; axis < 3; ++axis) {
    if (qDims[axis] != dims[axis]) {
      throwAtOffset(qName, 4 * axis,
                    "grid size " + std::to_string(qDims[axis]) + " on axis " +
                        std::to_string(axis) + " differs from " + std::to_string(dims[axis]) +
                        " in " + xyzName);
    }
  }
  const std::size_t qNeeded = kDimsBytes + kQHeaderBytes + 20 * n;
  if (solution.size() < qNeeded) {
    throwAtOffset(qName, static_cast<long long>(solution.size()),
                  "the file ends early: 5 arrays of " + std::to_string(n) + " float32 need " +
                      std::to_string(qNeeded) + " bytes");
  }

  TetMesh mesh;
  std::vector<float> coordinates(3 * n);
  detail::decodeSamples(grid.bytes() + kDimsBytes, 3 * n, detail::SampleType::F32, true,
                        coordinates.data());
  mesh.positions.resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    mesh.positions[p] = {coordinates[p], coordinates[n + p], coordinates[2 * n + p]};
    for (int axis = 0; axis < 3; ++axis) {
      if (!std::isfinite(coordinates[axis * n + p])) {
        throwAtOffset(xyzName, static_cast<long long>(kDimsBytes + 4 * (axis * n + p)),
                      "point " + std::to_string(p) + " has a non-finite coordinate");
      }
    }
  }
  std::vector<int32_t> iblank;
  if (hasIblank) {
    iblank.resize(n);
    detail::decodeIntegers(grid.bytes() + kDimsBytes + 12 * n, n, detail::SampleType::I32, true,
                           iblank.data());
  }

  std::vector<float> q5(5 * n);
  detail::decodeSamples(solution.bytes() + kDimsBytes + kQHeaderBytes, 5 * n,
                        detail::SampleType::F32, true, q5.data());
  std::array<std::vector<float>, kFieldNames.size()> values;
  for (auto& v : values) v.resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    const double rho = q5[p];
    const double mx = q5[n + p];
    const double my = q5[2 * n + p];
    const double mz = q5[3 * n + p];
    const double energy = q5[4 * n + p];
    const double momentum = std::sqrt(mx * mx + my * my + mz * mz);
    // Zero density (blanked points of some grids) has no velocity; report it as at rest.
    const double speed = rho != 0.0 ? momentum / rho : 0.0;
    const double pressure = (kGamma - 1.0) * (energy - 0.5 * rho * speed * speed);
    values[0][p] = static_cast<float>(rho);
    values[1][p] = static_cast<float>(speed);
    values[2][p] = static_cast<float>(pressure);
    values[3][p] = static_cast<float>(energy);
    values[4][p] = static_cast<float>(mx);
    values[5][p] = static_cast<float>(my);
    values[6][p] = static_cast<float>(mz);
  }
  mesh.fields.push_back({kFieldNames[static_cast<std::size_t>(chosenIndex)],
                         std::move(values[static_cast<std::size_t>(chosenIndex)])});
  for (std::size_t f = 0; f < kFieldNames.size(); ++f) {
    if (static_cast<int>(f) != chosenIndex)
      mesh.fields.push_back({kFieldNames[f], std::move(values[f])});
  }

  const long long ni = dims[0];
  const long long nj = dims[1];
  mesh.tets.reserve(static_cast<std::size_t>(cellCount) * 5);
  for (long long k = 0; k + 1 < dims[2]; ++k) {
    for (long long j = 0; j + 1 < nj; ++j) {
      for (long long i = 0; i + 1 < ni; ++i) {
        std::array<int32_t, 8> corner{};
        bool blanked = false;
        for (int b = 0; b < 8; ++b) {
          const long long id = (i + (b & 1)) + ni * ((j + ((b >> 1) & 1)) + nj * (k + (b >> 2)));
          corner[static_cast<std::size_t>(b)] = static_cast<int32_t>(id);
          if (hasIblank && iblank[static_cast<std::size_t>(id)] <= 0) blanked = true;
        }
        if (blanked) continue;
        const auto& split = (i + j + k) % 2 == 0 ? kEvenSplit : kOddSplit;
        for (const auto& t : split) {
          mesh.tets.push_back(
              {corner[static_cast<std::size_t>(t[0])], corner[static_cast<std::size_t>(t[1])],
               corner[static_cast<std::size_t>(t[2])], corner[static_cast<std::size_t>(t[3])]});
        }
      }
    }
  }
  if (mesh.tets.empty()) throwAtOffset(xyzName, 0, "every cell of the grid is blanked");
  return mesh;
}

}  // namespace vf
