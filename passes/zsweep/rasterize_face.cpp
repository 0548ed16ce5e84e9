// The rows' spans of face projection four rows at a time (rowSpans, rasterize_face.h), with AVX2.
#include <algorithm>
#include <cstdint>
#include <cstring>

#include <immintrin.h>

#include "passes/zsweep/rasterize_face.h"

namespace vf::detail {
namespace {

// Four rows' doubles, one per lane; lanes beyond the polygon's rows are computed and ignored.
using RowLanes = double __attribute__((vector_size(32)));
using RowMask = int64_t __attribute__((vector_size(32)));

using RowMask = int64_t __attribute__((vector_size(32)));

// The lanes of rowSpans whose root lies within the slack of a centre: the exact predicate moves
// the guess (clamped into the lane's span, as the scalar loop's) to the first pixel inside a lower
// edge, or the last one inside an upper edge. The inside of an edge along a row is one half-line
// (the fill rule keeps it so on the edge itself), so any guess in [lo - 1, hi + 2] ends there.
// A lane already empty stays so whatever this edge does, and its bounds may lie far outside the
// tile (roots of edges extrapolated to rows beyond the polygon's): it keeps its bound.
[[gnu::noinline, gnu::cold]] void exactBounds(const Edge& e, bool lower, int lanes, int o,
                                              const double* cy, const double* lo, const double* hi,
                                              double* bound) {
  for (int r = 0; r < 4; ++r) {
    if (!(lanes & (1 << r))) continue;
    if (lo[r] > hi[r]) {
      bound[r] = lower ? lo[r] : hi[r];
      continue;
    }
    const int l = static_cast<int>(lo[r]), h = static_cast<int>(hi[r]);
    const double y = cy[r];
    int f = static_cast<int>(std::clamp(bound[r], lo[r] - 1.0, hi[r] + 2.0));
    if (lower) {
      while (f > l && insideEdge(e.ax, e.ay, e.bx, e.by, f - 0.5, y, o)) --f;
      while (f <= h && !insideEdge(e.ax, e.ay, e.bx, e.by, f + 0.5, y, o)) ++f;
    } else {
      while (f < h && insideEdge(e.ax, e.ay, e.bx, e.by, f + 1.5, y, o)) ++f;
      while (f >= l && !insideEdge(e.ax, e.ay, e.bx, e.by, f + 0.5, y, o)) --f;
    }
    bound[r] = f;
  }
}

// The lanes of rowSpans' groups whose root lies within the slack of a centre, via exactBounds.
__attribute__((target("avx2,fma"))) inline void exactLanes(const Edge& e, bool lower, int lanes,
                                                           int o, const RowLanes& cy,
                                                           const RowLanes& lo, const RowLanes& hi,
                                                           RowLanes& bound) {
  double cyLanes[4], loLanes[4], hiLanes[4], boundLanes[4];
  std::memcpy(cyLanes, &cy, sizeof cyLanes);
  std::memcpy(loLanes, &lo, sizeof loLanes);
  std::memcpy(hiLanes, &hi, sizeof hiLanes);
  std::memcpy(boundLanes, &bound, sizeof boundLanes);
  exactBounds(e, lower, lanes, o, cyLanes, loLanes, hiLanes, boundLanes);
  std::memcpy(&bound, boundLanes, sizeof bound);
}

}  // namespace

__attribute__((target("avx2,fma"))) void rowSpans(const Edge* const* lowerEdges, int lowerCount,
                                                  const Edge* const* upperEdges, int upperCount,
                                                  int rowBegin, int rowEnd, int c0, int c1, int o,
                                                  int* spanLo, int* spanHi) {
  const RowMask magnitude = RowMask{} + 0x7fffffffffffffff;
  const __m256d loMost = _mm256_set1_pd(static_cast<double>(c1) + 1.0);
  const __m256d hiLeast = _mm256_set1_pd(static_cast<double>(c0) - 1.0);
  for (int j = rowBegin; j < rowEnd; j += 4) {
    const RowLanes cy = static_cast<double>(j) + RowLanes{0.5, 1.5, 2.5, 3.5};
    RowLanes lo = static_cast<double>(c0) - RowLanes{};
    RowLanes hi = static_cast<double>(c1) - RowLanes{};
    for (int k = 0; k < lowerCount; ++k) {
      // Inside from the first centre at or after the root: the centre nearest the root.
      const Edge& e = *lowerEdges[k];
      const RowLanes root = e.ax + (cy - e.ay) * e.slope;
      RowLanes bound =
          reinterpret_cast<RowLanes>(_mm256_floor_pd(reinterpret_cast<__m256d>(root + 0.5)));
      const RowLanes distance =
          reinterpret_cast<RowLanes>(reinterpret_cast<RowMask>(root - bound) & magnitude);
      const int exact = _mm256_movemask_pd(reinterpret_cast<__m256d>(distance >= e.exactBeyond));
      if (exact != 0) [[unlikely]]
        exactLanes(e, true, exact, o, cy, lo, hi, bound);
      lo = reinterpret_cast<RowLanes>(
          _mm256_max_pd(reinterpret_cast<__m256d>(lo), reinterpret_cast<__m256d>(bound)));
    }
    for (int k = 0; k < upperCount; ++k) {
      // Inside up to the last centre strictly before the root: the one before the nearest.
      const Edge& e = *upperEdges[k];
      const RowLanes root = e.ax + (cy - e.ay) * e.slope;
      const RowLanes nearest =
          reinterpret_cast<RowLanes>(_mm256_floor_pd(reinterpret_cast<__m256d>(root + 0.5)));
      const RowLanes distance =
          reinterpret_cast<RowLanes>(reinterpret_cast<RowMask>(root - nearest) & magnitude);
      RowLanes bound = nearest - 1.0;
      const int exact = _mm256_movemask_pd(reinterpret_cast<__m256d>(distance >= e.exactBeyond));
      if (exact != 0) [[unlikely]]
        exactLanes(e, false, exact, o, cy, lo, hi, bound);
      hi = reinterpret_cast<RowLanes>(
          _mm256_min_pd(reinterpret_cast<__m256d>(hi), reinterpret_cast<__m256d>(bound)));
    }
    // Roots far beyond the span leave bounds far beyond it: back into int range, still empty.
    const __m256d loInRange = _mm256_min_pd(reinterpret_cast<__m256d>(lo), loMost);
    const __m256d hiInRange = _mm256_max_pd(reinterpret_cast<__m256d>(hi), hiLeast);
    const int r = j - rowBegin;
    _mm_storeu_si128(reinterpret_cast<__m128i*>(spanLo + r), _mm256_cvttpd_epi32(loInRange));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(spanHi + r), _mm256_cvttpd_epi32(hiInRange));
  }
}

}  // namespace vf::detail
