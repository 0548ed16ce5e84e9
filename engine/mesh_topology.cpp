// buildTopology: unique faces, face -> cell incidence and cell -> face incidence.
//
// Understanding: every tet contributes four triangles (the face opposite each of its vertices),
// each keyed by its ascending vertex ids (a, b, c). The triangles are put in (a, b, c, tet) order
// by a two-level radix sort: first a scatter by a's high bits into a few thousand coarse buckets,
// from fixed chunks of tets at precomputed offsets (no atomics, and each chunk writes its tets in
// order, so within a bucket the tet ids ascend); then, per coarse bucket, in cache, a stable
// counting sort by a's low bits and a stable insertion sort by (b, c). Equal (a, b, c) runs are one
// face, in lexicographic order. Every position is fixed by the data alone, so the result does not
// depend on the thread count or the scheduling.
#include <algorithm>
#include <atomic>
#include <limits>
#include <string>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include "engine/error.h"
#include "engine/large_array.h"
#include "engine/mesh.h"
#include "engine/threads.h"

namespace vf {
namespace {

// One tet face filed under its smallest vertex a: the other two ids, ascending, and
// (tet << 2 | local face). a itself is implied by the entry's position once sorted.
struct FaceEntry {
  int32_t b;
  int32_t c;
  uint32_t code;
};

uint64_t tailKey(const FaceEntry& e) {
  return static_cast<uint64_t>(static_cast<uint32_t>(e.b)) << 32 | static_cast<uint32_t>(e.c);
}

// The face opposite local vertex `local`, ascending.
TriFace sortedFace(const Tet& t, int local) {
  int32_t v[3];
  int n = 0;
  for (int i = 0; i < 4; ++i) {
    if (i != local) v[n++] = t[i];
  }
  if (v[0] > v[1]) std::swap(v[0], v[1]);
  if (v[1] > v[2]) std::swap(v[1], v[2]);
  if (v[0] > v[1]) std::swap(v[0], v[1]);
  return {v[0], v[1], v[2]};
}

// Stable sort of one vertex's entries by (b, c): insertion sort for the usual few dozen, the
// library's merge sort when a vertex is shared by very many tets.
void sortTail(FaceEntry* first, FaceEntry* last) {
  constexpr std::ptrdiff_t kInsertionMax = 64;
  if (last - first > kInsertionMax) {
    std::stable_sort(first, last, [](const FaceEntry& x, const FaceEntry& y) {
      return tailKey(x) < tailKey(y);
    });
    return;
  }
  for (FaceEntry* i = first + 1; i < last; ++i) {
    const FaceEntry e = *i;
    const uint64_t key = tailKey(e);
    FaceEntry* j = i;
    while (j > first && tailKey(*(j - 1)) > key) {
      *j = *(j - 1);
      --j;
    }
    *j = e;
  }
}

constexpr std::size_t kVertexGrain = 1024;
constexpr std::size_t kItemGrain = 4096;
// Coarse buckets hold this many consecutive vertex ids (a power of two): about 24 entries per
// vertex make a bucket of ~100 KB, which stays in L2 for the in-bucket sorts.
constexpr int kCoarseShift = 8;
constexpr std::size_t kCoarseWidth = std::size_t{1} << kCoarseShift;
// Fixed chunks of tets for the scatter, so that the offsets depend only on the data.
constexpr std::size_t kMaxChunks = 64;
constexpr std::size_t kMinChunkTets = 1 << 14;

void checkIndices(const TetMesh& mesh) {
  const auto vertexCount = static_cast<int64_t>(mesh.vertexCount());
  std::atomic<int64_t> firstBad{std::numeric_limits<int64_t>::max()};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.tetCount(), kItemGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t t = r.begin(); t != r.end(); ++t) {
                        for (int32_t v : mesh.tets[t]) {
                          if (v < 0 || v >= vertexCount) {
                            int64_t seen = firstBad.load();
                            const auto tet = static_cast<int64_t>(t);
                            while (tet < seen && !firstBad.compare_exchange_weak(seen, tet)) {
                            }
                            break;
                          }
                        }
                      }
                    });
  if (firstBad.load() != std::numeric_limits<int64_t>::max()) {
    throw DataError("tet " + std::to_string(firstBad.load()) + ": vertex index out of range [0, " +
                    std::to_string(vertexCount) + ")");
  }
}

}  // namespace

MeshTopology buildTopology(const TetMesh& mesh) {
  MeshTopology topo;
  const std::size_t vertexCount = mesh.vertexCount();
  const std::size_t tetCount = mesh.tetCount();
  // The code packs tet << 2 in 32 bits; face ids are int32 by the header's contract.
  constexpr std::size_t kMaxTets = std::size_t{1} << 29;
  if (tetCount >= kMaxTets) {
    throw DataError("mesh has " + std::to_string(tetCount) + " tets; at most " +
                    std::to_string(kMaxTets - 1) + " are supported");
  }
  if (vertexCount >= static_cast<std::size_t>(std::numeric_limits<int32_t>::max())) {
    throw DataError("mesh has too many vertices: " + std::to_string(vertexCount));
  }
  checkIndices(mesh);
  if (tetCount == 0) return topo;

  // 1. Per chunk, how many faces fall in each coarse bucket.
  const std::size_t coarseCount = (vertexCount + kCoarseWidth - 1) >> kCoarseShift;
  const std::size_t chunkCount = std::clamp<std::size_t>(tetCount / kMinChunkTets, 1, kMaxChunks);
  auto chunkBegin = [&](std::size_t k) { return tetCount * k / chunkCount; };
  std::vector<int64_t> offset(chunkCount * coarseCount, 0);
  tbb::parallel_for(std::size_t{0}, chunkCount, [&](std::size_t k) {
    int64_t* count = offset.data() + k * coarseCount;
    for (std::size_t t = chunkBegin(k); t < chunkBegin(k + 1); ++t) {
      const Tet& tet = mesh.tets[t];
      // The smallest vertex of the face opposite local vertex i is the tet's smallest vertex,
      // unless i is that vertex, in which case it is the second smallest.
      int32_t lo = std::min(tet[0], tet[1]), second = std::max(tet[0], tet[1]);
      for (int i = 2; i < 4; ++i) {
        if (tet[i] < lo) {
          second = lo;
          lo = tet[i];
        } else if (tet[i] < second) {
          second = tet[i];
        }
      }
      count[lo >> kCoarseShift] += 3;
      count[second >> kCoarseShift] += 1;
    }
  });
  // Bucket-major offsets: bucket c holds chunk 0's entries, then chunk 1's, ...
  std::vector<int64_t> coarseStart(coarseCount + 1);
  {
    int64_t sum = 0;
    for (std::size_t c = 0; c < coarseCount; ++c) {
      coarseStart[c] = sum;
      for (std::size_t k = 0; k < chunkCount; ++k) {
        const int64_t n = offset[k * coarseCount + c];
        offset[k * coarseCount + c] = sum;
        sum += n;
      }
    }
    coarseStart[coarseCount] = sum;
  }

  // 2. Scatter by coarse bucket; a's low bits go to a side array until step 3 has used them.
  std::vector<FaceEntry> entries;
  resizeLarge(entries, 4 * tetCount);
  std::vector<uint8_t> lowBits;
  resizeLarge(lowBits, 4 * tetCount);
  tbb::parallel_for(std::size_t{0}, chunkCount, [&](std::size_t k) {
    int64_t* cursor = offset.data() + k * coarseCount;
    for (std::size_t t = chunkBegin(k); t < chunkBegin(k + 1); ++t) {
      for (int local = 0; local < 4; ++local) {
        const TriFace f = sortedFace(mesh.tets[t], local);
        const int64_t at = cursor[f[0] >> kCoarseShift]++;
        entries[at] = {f[1], f[2], static_cast<uint32_t>(t << 2 | static_cast<unsigned>(local))};
        lowBits[at] = static_cast<uint8_t>(f[0] & (kCoarseWidth - 1));
      }
    }
  });
  std::vector<int64_t>().swap(offset);

  // 3. Per coarse bucket: stable counting sort by a, stable sort by (b, c); count unique faces.
  std::vector<int64_t> bucketStart(vertexCount + 1);
  std::vector<int32_t> faceCount(vertexCount, 0);
  PerThread<std::vector<FaceEntry>> scratchPerThread;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, coarseCount, 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::vector<FaceEntry>& scratch = scratchPerThread.local();
                      for (std::size_t c = r.begin(); c != r.end(); ++c) {
                        FaceEntry* first = entries.data() + coarseStart[c];
                        const uint8_t* low = lowBits.data() + coarseStart[c];
                        const std::size_t n =
                            static_cast<std::size_t>(coarseStart[c + 1] - coarseStart[c]);
                        const std::size_t v0 = c << kCoarseShift;
                        const std::size_t width = std::min(kCoarseWidth, vertexCount - v0);
                        int64_t starts[kCoarseWidth + 1] = {};
                        for (std::size_t i = 0; i < n; ++i) ++starts[low[i] + 1];
                        for (std::size_t i = 0; i < width; ++i) starts[i + 1] += starts[i];
                        scratch.assign(first, first + n);
                        int64_t fill[kCoarseWidth];
                        std::copy(starts, starts + width, fill);
                        for (std::size_t i = 0; i < n; ++i) first[fill[low[i]]++] = scratch[i];
                        for (std::size_t i = 0; i < width; ++i) {
                          FaceEntry* vf = first + starts[i];
                          FaceEntry* vl = first + starts[i + 1];
                          sortTail(vf, vl);
                          int32_t unique = 0;
                          for (FaceEntry* e = vf; e != vl; ++e) {
                            if (e == vf || e->b != (e - 1)->b || e->c != (e - 1)->c) ++unique;
                          }
                          faceCount[v0 + i] = unique;
                          bucketStart[v0 + i] = coarseStart[c] + starts[i];
                        }
                      }
                    });
  bucketStart[vertexCount] = coarseStart[coarseCount];
  std::vector<uint8_t>().swap(lowBits);
  std::vector<int64_t> faceStart(vertexCount + 1);
  {
    int64_t sum = 0;
    for (std::size_t v = 0; v < vertexCount; ++v) {
      faceStart[v] = sum;
      sum += faceCount[v];
    }
    faceStart[vertexCount] = sum;
  }
  const int64_t totalFaces = faceStart[vertexCount];
  if (totalFaces >= std::numeric_limits<int32_t>::max() / 3) {
    throw DataError("mesh has too many faces: " + std::to_string(totalFaces));
  }

  // 4. Faces, their cells and the cells' faces.
  resizeLarge(topo.faces, static_cast<std::size_t>(totalFaces));
  resizeLarge(topo.faceCells, static_cast<std::size_t>(totalFaces));
  resizeLarge(topo.cellFaces, tetCount);
  const auto vertexRange = tbb::blocked_range<std::size_t>(0, vertexCount, kVertexGrain);
  std::atomic<std::size_t> boundary{0};
  std::atomic<std::size_t> nonManifold{0};
  tbb::parallel_for(vertexRange, [&](const tbb::blocked_range<std::size_t>& r) {
    std::size_t localBoundary = 0;
    std::size_t localNonManifold = 0;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const FaceEntry* first = entries.data() + bucketStart[v];
      const FaceEntry* last = entries.data() + bucketStart[v + 1];
      auto face = static_cast<int32_t>(faceStart[v]);
      for (const FaceEntry* e = first; e != last;) {
        const FaceEntry* run = e;
        while (run != last && run->b == e->b && run->c == e->c) ++run;
        const std::ptrdiff_t uses = run - e;
        topo.faces[face] = {static_cast<int32_t>(v), e->b, e->c};
        topo.faceCells[face] = {static_cast<int32_t>(e->code >> 2),
                                uses > 1 ? static_cast<int32_t>(e[1].code >> 2) : -1};
        if (uses == 1) ++localBoundary;
        if (uses > 2) ++localNonManifold;
        for (; e != run; ++e) topo.cellFaces[e->code >> 2][e->code & 3u] = face;
        ++face;
      }
    }
    boundary.fetch_add(localBoundary, std::memory_order_relaxed);
    nonManifold.fetch_add(localNonManifold, std::memory_order_relaxed);
  });
  topo.boundaryFaceCount = boundary.load();
  topo.nonManifoldFaceCount = nonManifold.load();
  return topo;
}

}  // namespace vf
