#pragma once
// The passes of the mesh reference (passes/reference/README.md): cell binning on screen and the
// per-pixel trace (each candidate cell intersected with the ray on its own, the chords integrated
// by the reference's own optics). Each is a pure function of the mesh, the view and its inputs.
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/camera.h"
#include "engine/image.h"
#include "engine/mesh.h"
#include "passes/reference/optics.h"

namespace vf::detail {

// The view-independent data the passes read, in double precision.
struct ReferenceMesh {
  std::vector<glm::dvec3> positions;
  std::vector<double> scalars;
  const TetMesh* mesh = nullptr;
  glm::dvec3 boundsLo{0.0}, boundsHi{0.0};
};

// Cells by screen bin (bins of binSizePx^2 pixels), plus the cells every pixel must test: in a
// perspective view those reaching the eye's plane, whose projection is unbounded.
struct CellBins {
  int binSizePx = 8;
  int binsX = 0, binsY = 0;
  std::vector<int64_t> offsets;  // CSR, binsX * binsY + 1 entries
  std::vector<int32_t> cells;
  std::vector<int32_t> everywhere;
};

// Screen bounds of every cell, binned. Cells no pixel ray can reach (outside the image, wholly in
// front of the near depth or behind the eye) are dropped.
CellBins binCells(const ReferenceMesh& mesh, const View& view, int binSizePx);

// The part of a ray inside one cell: ray parameters t0 < t1 (clipped to t >= startDepth) and the
// scalar at both ends (the field is linear in the cell, so along the chord).
struct CellChord {
  double t0, t1;
  double s0, s1;
};

// The chord of the ray through a closed tet whose faces on the ray's plane are shared by a tie
// rule (README "Definition"); false when the ray misses the cell, the cell is degenerate or holds
// a non-finite coordinate or scalar.
bool cellChord(const ReferenceMesh& mesh, int32_t cell, const Ray& ray, double startDepth,
               CellChord& chord);

// A stretch of a ray on which one medium's extinction (per world unit) and color are linear in t.
struct MediumPiece {
  double t0, t1;
  double tau0, tau1;
  glm::dvec3 color0, color1;
};

// Per-thread reusable scratch and counters of the trace pass.
struct TraceScratch {
  std::vector<MediumPiece> pieces;
  std::vector<double> depths;
  std::vector<int32_t> active;
  int64_t chords = 0;
  int64_t intervals = 0;
  double busySeconds = 0.0;
  int worker = -1;
};

// Splits a chord at the transfer function's breakpoints into pieces (appended to pieces); pieces
// of zero extinction are left out (they emit and absorb nothing).
void appendPieces(const ReferenceTransfer& transfer, const CellChord& chord,
                  std::vector<MediumPiece>& pieces);

// Integrates the media along one ray, front to back: where pieces overlap their extinctions and
// emissions add. worldPerDepth converts t to world length. Returns premultiplied RGBA.
glm::dvec4 integratePieces(std::vector<MediumPiece>& pieces, double worldPerDepth,
                           TraceScratch& scratch);

struct TraceContext {
  const ReferenceMesh* mesh;
  const View* view;
  const CellBins* bins;
  const ReferenceTransfer* transfer;
};

// Traces every pixel of one bin into image (pixels of other bins are untouched).
void traceBin(const TraceContext& context, int binX, int binY, TraceScratch& scratch, Image& image);

}  // namespace vf::detail
