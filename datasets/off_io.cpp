// ZSWEEP .off tetrahedral meshes: "nv nt" (one line or two, optionally after an OFF/TOFF
// keyword), nv lines "x y z s", nt lines "i j k l" with 0-based indices.
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>

#include "datasets/mesh_io.h"
#include "datasets/reader_support.h"
#include "engine/atomic_file.h"
#include "engine/error.h"

namespace vf {
namespace {

// The shortest record is "0 0 0 0\n"; a header claiming more records than the file can hold this
// way is refused before anything is allocated.
constexpr long long kMinRecordBytes = 8;

long long readCount(detail::TextCursor& in, const char* what) {
  const long long count = in.integer(what);
  if (count < 0) in.fail(std::string(what) + " " + std::to_string(count) + " is negative");
  if (count > std::numeric_limits<int32_t>::max()) {
    in.fail(std::string(what) + " " + std::to_string(count) + " exceeds the supported maximum " +
            std::to_string(std::numeric_limits<int32_t>::max()));
  }
  return count;
}

// Reads value `index` (0-based) of a record of `count` values that must share one line.
void requireOnLine(detail::TextCursor& in, const char* record, long long recordIndex, int index,
                   int count, const char* layout) {
  if (index > 0 && in.atLineEnd()) {
    in.fail(std::string(record) + " " + std::to_string(recordIndex) + ": the line ends after " +
            std::to_string(index) + " of " + std::to_string(count) + " values (" + layout + ")");
  }
}

void appendFloat(std::string& out, float value) {
  char buffer[32];
  // Shortest representation that reads back to the same float: the round trip is bit-exact.
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, result.ptr);
}

void appendInt(std::string& out, long long value) {
  char buffer[24];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, result.ptr);
}

}  // namespace

TetMesh readOffMesh(const std::filesystem::path& path) {
  const detail::FileBuffer file(path);
  detail::TextCursor in(file.text(), path.string());
  in.setHashComments(true);

  if (!in.acceptWord("OFF")) in.acceptWord("TOFF");
  const long long vertexCount = readCount(in, "vertex count");
  const long long tetCount = readCount(in, "tetrahedron count");
  if (!in.atLineEnd()) {
    in.fail("unexpected '" + std::string(in.peekToken()) +
            "' after the vertex and tetrahedron counts");
  }
  if (vertexCount == 0 || tetCount == 0) {
    in.fail("the header declares " + std::to_string(vertexCount) + " vertices and " +
            std::to_string(tetCount) + " tetrahedra; a mesh needs at least one of each");
  }
  const long long neededBytes = (vertexCount + tetCount) * kMinRecordBytes - 1;
  if (neededBytes > static_cast<long long>(in.remaining())) {
    in.fail("the header declares " + std::to_string(vertexCount) + " vertices and " +
            std::to_string(tetCount) + " tetrahedra, which need at least " +
            std::to_string(neededBytes) + " bytes, but only " + std::to_string(in.remaining()) +
            " bytes follow");
  }

  TetMesh mesh;
  mesh.positions.resize(static_cast<std::size_t>(vertexCount));
  ScalarField scalar{"scalar", std::vector<float>(static_cast<std::size_t>(vertexCount))};
  constexpr const char* kVertexLayout = "x y z s";
  for (long long v = 0; v < vertexCount; ++v) {
    float values[4];
    for (int c = 0; c < 4; ++c) {
      requireOnLine(in, "vertex", v, c, 4, kVertexLayout);
      values[c] = in.floatValue("a number (vertex x y z s)");
    }
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(values[c])) {
        in.fail("vertex " + std::to_string(v) + ": coordinate " + "xyz"[c] + " is not finite");
      }
    }
    if (!in.atLineEnd()) {
      in.fail("vertex " + std::to_string(v) + ": more than 4 values on the line (" + kVertexLayout +
              ")");
    }
    mesh.positions[static_cast<std::size_t>(v)] = {values[0], values[1], values[2]};
    scalar.values[static_cast<std::size_t>(v)] = values[3];
  }

  mesh.tets.resize(static_cast<std::size_t>(tetCount));
  constexpr const char* kTetLayout = "i j k l";
  for (long long t = 0; t < tetCount; ++t) {
    Tet& tet = mesh.tets[static_cast<std::size_t>(t)];
    for (int c = 0; c < 4; ++c) {
      requireOnLine(in, "tetrahedron", t, c, 4, kTetLayout);
      const long long id = in.integer("a vertex index (tetrahedron i j k l)");
      if (id < 0 || id >= vertexCount) {
        in.fail("tetrahedron " + std::to_string(t) + ": vertex index " + std::to_string(id) +
                " is out of range [0, " + std::to_string(vertexCount) + ")");
      }
      tet[static_cast<std::size_t>(c)] = static_cast<int32_t>(id);
    }
    if (!in.atLineEnd()) {
      in.fail("tetrahedron " + std::to_string(t) + ": more than 4 values on the line (" +
              kTetLayout + ")");
    }
  }
  if (!in.atEnd()) {
    in.fail("unexpected '" + std::string(in.peekToken()) + "' after the " +
            std::to_string(tetCount) + " tetrahedra the header declares");
  }
  mesh.fields.push_back(std::move(scalar));
  return mesh;
}

void writeOffMesh(const TetMesh& mesh, const std::filesystem::path& path) {
  const std::vector<float>* scalars = nullptr;
  if (!mesh.fields.empty()) {
    scalars = &mesh.fields.front().values;
    if (scalars->size() != mesh.positions.size()) {
      throw DataError(path.string() + ": field '" + mesh.fields.front().name + "' has " +
                      std::to_string(scalars->size()) + " values for " +
                      std::to_string(mesh.positions.size()) + " vertices");
    }
  }
  std::string out;
  out.reserve(mesh.positions.size() * 48 + mesh.tets.size() * 32 + 32);
  // Counts on two lines, as in the original ZSWEEP files.
  appendInt(out, static_cast<long long>(mesh.positions.size()));
  out += '\n';
  appendInt(out, static_cast<long long>(mesh.tets.size()));
  out += '\n';
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const glm::vec3& p = mesh.positions[v];
    appendFloat(out, p.x);
    out += ' ';
    appendFloat(out, p.y);
    out += ' ';
    appendFloat(out, p.z);
    out += ' ';
    appendFloat(out, scalars != nullptr ? (*scalars)[v] : 0.0f);
    out += '\n';
  }
  for (const Tet& tet : mesh.tets) {
    for (int c = 0; c < 4; ++c) {
      appendInt(out, tet[static_cast<std::size_t>(c)]);
      out += c < 3 ? ' ' : '\n';
    }
  }

  writeFileAtomically(path, out);
}

}  // namespace vf
