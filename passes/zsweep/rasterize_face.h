#pragma once
// Face projection, ZSWEEP's inner step (paper section 3, step (c): "the ray intersections for the
// pixels that overlap with the faces are computed"): the tile pixels whose centres a projected
// face covers, each with the face's depth and scalar there, handed to a sink in row order. Private
// to passes/zsweep; the sweep (sweep_tile.cpp) inserts them into its pixel lists.
//
// Coverage is exact: a row's span is bounded by each edge's crossing of the row, computed in
// double with a slack within which the exact predicate (insideEdge) decides, so faces sharing an
// edge or vertex agree on every pixel centre (no cracks, no double hits).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "passes/zsweep/zsweep_types.h"

namespace vf::detail {

// Slack on the double-precision crossing abscissa of an edge with a pixel row, relative to the
// magnitudes involved; within it the exact predicate decides (a few thousand ulps: generous).
inline constexpr double kRootSlack = 1e-12;

// The first pixel centre at or after x, for x in [-0.5, 2^30) (a row edge's root past the early
// outs, which put it at least half a pixel minus the slack right of 0): floor(x + 0.5) by
// truncation, one conversion instead of firstCentreAtOrAfter's exact rounding. It is one off only
// when x + 0.5 rounds to an integer, x then lying within rounding of the centre it reports or of
// the one before, so the rasterizer's slack test hands the row edge to the exact predicate.
inline int centreNear(double x) {
  return static_cast<int>(x + 0.5);
}

// An edge a -> b of a projected polygon, as the row loops use it.
struct Edge {
  double ax, ay, bx, by;
  double slope;  // (bx - ax) / (by - ay), unused for horizontal edges
  // kRootSlack relative to the largest magnitudes of the face's rows; not finite when the rows'
  // crossings are not (never for finite polygons), and then the edge is tested pixel by pixel.
  double slack;
  // 0.5 - slack: a root farther than this from its nearest pixel index lies within the slack of a
  // centre (k + 0.5), where the exact predicate decides.
  double exactBeyond;
  enum Kind { kLower, kUpper, kHorizontal } kind;
};

// The spans [spanLo[r], spanHi[r]] of rows rowBegin + r < rowEnd, four rows at a time (AVX2; each
// array holds rowEnd - rowBegin rounded up to a multiple of 4 entries). Each lane does what the
// scalar row loop in rasterizeFace does for its row (the root's nearest centre, the slack test, the
// exact predicate where it fails), so the spans are the same whichever computes them.
void rowSpans(const Edge* const* lowerEdges, int lowerCount, const Edge* const* upperEdges,
              int upperCount, int rowBegin, int rowEnd, int c0, int c1, int o, int* spanLo,
              int* spanHi);

// Depth and scalar of the pixels [lo, hi] of a row, handed to the sink. interpolate(i, a, b)
// gives a and b (FaceRaster) at pixel i.
template <class Sink, class Interpolate>
[[gnu::always_inline]] inline void emitSpan(Sink& sink, const FaceRaster& r, int32_t rowBase,
                                            int lo, int hi, bool perspective,
                                            const Interpolate& interpolate) {
  for (int i = lo; i <= hi; ++i) {
    float depth = 0.f, scalar = 0.f;
    interpolate(i, depth, scalar);
    if (perspective) {
      depth = 1.0f / depth;
      scalar = scalar * depth;
    }
    // Clamped to the face's ranges; NaN (a = 0 on a degenerate face) becomes the minimum.
    depth = depth > r.depthMin ? depth : r.depthMin;
    depth = depth < r.depthMax ? depth : r.depthMax;
    scalar = scalar > r.scalarMin ? scalar : r.scalarMin;
    scalar = scalar < r.scalarMax ? scalar : r.scalarMax;
    sink(rowBase + i, depth, scalar);
  }
}

// Projects face `face` of the frame's setup into the tile: sink(pixel, depth, scalar) for every
// covered pixel (its index in the tile, row by row), rows top to bottom, each left to right.
// Returns how many it handed over. vectorSpans computes the rows' spans with rowSpans (the same
// spans), in `spans`. The sink is a template parameter, passed by value, so that its insertion
// inlines into the row loops with its state in registers.
template <class Sink>
int64_t rasterizeFace(const FrameSetup& setup, const MeshTopology& topology, int32_t face,
                      const TileRect& tile, bool vectorSpans, RowSpanBuffers& spans, Sink sink) {
  const FaceRaster& r = setup.rasters[face];
  const ScreenRect& rect = setup.rects[face];

  double px[4], py[4];
  float pa[4] = {r.a0, r.ax, r.ay, 0.f}, pb[4] = {r.b0, r.bx, r.by, 0.f};
  int count = 3;
  if (r.polygon < 0) {
    const TriFace& tri = topology.faces[face];
    for (int k = 0; k < 3; ++k) {
      px[k] = setup.screenX[tri[k]];
      py[k] = setup.screenY[tri[k]];
    }
  } else {
    const ScreenPolygon& poly = setup.polygons[r.polygon];
    count = poly.count;
    for (int k = 0; k < count; ++k) {
      px[k] = poly.x[k];
      py[k] = poly.y[k];
      pa[k] = poly.a[k];
      pb[k] = poly.b[k];
    }
  }
  const int o = r.orientation;
  Edge edges[4];
  for (int k = 0; k < count; ++k) {
    Edge& e = edges[k];
    e.ax = px[k];
    e.ay = py[k];
    e.bx = px[(k + 1) % count];
    e.by = py[(k + 1) % count];
    if (e.ay == e.by) {
      e.kind = Edge::kHorizontal;
      e.slope = 0;
    } else {
      e.slope = (e.bx - e.ax) / (e.by - e.ay);
      // Inside means o * orient > 0, and orient grows with x at rate (ay - by).
      e.kind = (o > 0) == (e.ay > e.by) ? Edge::kLower : Edge::kUpper;
    }
  }

  const int c0 = std::max(static_cast<int>(rect.x0), tile.x0);
  const int c1 = std::min(static_cast<int>(rect.x1), tile.x1) - 1;
  const int j0 = std::max(static_cast<int>(rect.y0), tile.y0);
  const int j1 = std::min(static_cast<int>(rect.y1), tile.y1);
  if (c0 > c1) return 0;
  const bool perspective = setup.perspective;
  const int w = tile.width();
  const float anchorX = anchorOf(rect.x0, rect.x1);
  const float anchorY = anchorOf(rect.y0, rect.y1);
  // Edges sorted by what they do to a row: a horizontal edge keeps the rows on one side of it
  // (decided once here), a lower edge bounds each row's span from the left, an upper edge from
  // the right, and an edge whose crossings are not finite pixel by pixel. A row's span is the
  // intersection of every edge's inside, so the order in which the edges cut it is free.
  int rowBegin = j0, rowEnd = j1;
  const Edge* lowerEdges[4];
  const Edge* upperEdges[4];
  const Edge* pixelEdges[4];
  int lowerCount = 0, upperCount = 0, pixelCount = 0;
  for (int k = 0; k < count; ++k) {
    Edge& e = edges[k];
    if (e.kind == Edge::kHorizontal) {
      // Rows at or below the edge (cy >= ay) see it with the sign of its direction, rows above
      // with the other; a zero-length edge has neither and covers nothing.
      const int sx = e.bx > e.ax ? 1 : (e.bx < e.ax ? -1 : 0);
      if (sx == 0) return 0;
      const int firstAtOrBelow = static_cast<int>(
          std::clamp(firstCentreAtOrAfter(e.ay), static_cast<double>(j0), static_cast<double>(j1)));
      if (sx == o) {
        rowBegin = std::max(rowBegin, firstAtOrBelow);
      } else {
        rowEnd = std::min(rowEnd, firstAtOrBelow);
      }
      continue;
    }
    // One slack per edge, for its farthest row from its start: a wider zone of exact decisions
    // than each row's own would be, so every decision stays exact.
    const double rowsReach = std::max(std::fabs(j0 + 0.5 - e.ay), std::fabs(j1 - 0.5 - e.ay));
    e.slack = kRootSlack * (1.0 + std::fabs(e.ax) + rowsReach * std::fabs(e.slope));
    e.exactBeyond = 0.5 - e.slack;
    if (!std::isfinite(e.slack)) {
      pixelEdges[pixelCount++] = &e;
    } else if (e.kind == Edge::kLower) {
      lowerEdges[lowerCount++] = &e;
    } else {
      upperEdges[upperCount++] = &e;
    }
  }

  // Depth and scalar of the row's covered pixels [lo, hi], to the sink. (The tile's corner in
  // locals: the sink's stores might alias the tile's fields, which would be reloaded every row.)
  const int tileX0 = tile.x0, tileY0 = tile.y0;
  int64_t added = 0;
  auto emitRow = [&](int j, int lo, int hi) __attribute__((always_inline)) {
    if (lo > hi) return;
    const double cy = j + 0.5;

    const float dy = static_cast<float>(cy) - anchorY;
    const float rowA = r.a0 + r.ay * dy;
    const float rowB = r.b0 + r.by * dy;
    const int32_t rowBase = (j - tileY0) * w - tileX0;
    added += hi - lo + 1;
    if (!r.edgeOn) {
      emitSpan(sink, r, rowBase, lo, hi, perspective, [&](int i, float& a, float& b) {
        const float dx = (static_cast<float>(i) + 0.5f) - anchorX;
        a = rowA + r.ax * dx;
        b = rowB + r.bx * dx;
      });
      return;
    }
    // Edge-on: each pixel takes the middle of its ray's chord through the face.
    emitSpan(sink, r, rowBase, lo, hi, perspective, [&](int i, float& a, float& b) {
      double chordA = 0, chordB = 0;
      if (edgeOnChordMiddle(px, py, pa, pb, count, i + 0.5, cy, chordA, chordB)) {
        a = static_cast<float>(chordA);
        b = static_cast<float>(chordB);
      } else {
        a = b = 0.f;
        for (int v = 0; v < count; ++v) {
          a += pa[v] / static_cast<float>(count);
          b += pb[v] / static_cast<float>(count);
        }
      }
    });
  };
  if (vectorSpans && pixelCount == 0 && rowBegin < rowEnd) {
    const std::size_t rows = static_cast<std::size_t>(rowEnd - rowBegin);
    if (spans.lo.size() < rows + 4) {
      spans.lo.resize(rows + 4);
      spans.hi.resize(rows + 4);
    }
    const int* spanLo = spans.lo.data();
    const int* spanHi = spans.hi.data();
    rowSpans(lowerEdges, lowerCount, upperEdges, upperCount, rowBegin, rowEnd, c0, c1, o,
             spans.lo.data(), spans.hi.data());
    for (int j = rowBegin; j < rowEnd; ++j) emitRow(j, spanLo[j - rowBegin], spanHi[j - rowBegin]);
    return added;
  }
  for (int j = rowBegin; j < rowEnd; ++j) {
    const double cy = j + 0.5;
    int lo = c0, hi = c1;
    for (int k = 0; k < lowerCount && lo <= hi; ++k) {
      // Inside from the first centre at or after the root.
      const Edge& e = *lowerEdges[k];
      const double root = e.ax + (cy - e.ay) * e.slope;
      if (lo + 0.5 > root + e.slack) continue;
      if (hi + 0.5 < root - e.slack) {
        lo = hi + 1;
        break;
      }
      int first = centreNear(std::clamp(root, lo - 1.0, hi + 2.0));
      // Within the slack of the centre first or of the one before: decided exactly.
      if (std::fabs(root - first) >= e.exactBeyond) {
        while (first > lo && insideEdge(e.ax, e.ay, e.bx, e.by, first - 0.5, cy, o)) --first;
        while (first <= hi && !insideEdge(e.ax, e.ay, e.bx, e.by, first + 0.5, cy, o)) ++first;
      }
      lo = std::max(lo, first);
    }
    for (int k = 0; k < upperCount && lo <= hi; ++k) {
      // Inside up to the last centre strictly before the root.
      const Edge& e = *upperEdges[k];
      const double root = e.ax + (cy - e.ay) * e.slope;
      if (hi + 0.5 < root - e.slack) continue;
      if (lo + 0.5 > root + e.slack) {
        hi = lo - 1;
        break;
      }
      int last = centreNear(std::clamp(root, lo - 1.0, hi + 2.0)) - 1;
      if (std::fabs(root - (last + 1)) >= e.exactBeyond) {
        while (last < hi && insideEdge(e.ax, e.ay, e.bx, e.by, last + 1.5, cy, o)) ++last;
        while (last >= lo && !insideEdge(e.ax, e.ay, e.bx, e.by, last + 0.5, cy, o)) --last;
      }
      hi = std::min(hi, last);
    }
    for (int k = 0; k < pixelCount; ++k) {
      const Edge& e = *pixelEdges[k];
      while (lo <= hi && !insideEdge(e.ax, e.ay, e.bx, e.by, lo + 0.5, cy, o)) ++lo;
      while (hi >= lo && !insideEdge(e.ax, e.ay, e.bx, e.by, hi + 0.5, cy, o)) --hi;
    }
    emitRow(j, lo, hi);
  }
  return added;
}

}  // namespace vf::detail
