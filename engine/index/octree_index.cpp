// The paper's index (section 3): an octree over the mesh vertices; each leaf lists the faces whose
// bounding box meets the leaf's box. A tile's faces are those of the leaves whose box projects
// into the tile's screen rectangle.
//
// Every node splits into all eight children, empty ones included, so the leaves cover the root box
// (the vertices' bounds): any point of any face lies in some leaf box, and that leaf lists the
// face. A face reaching a tile does so through a point whose leaf projects into the tile, which
// makes the query a superset of the faces touching the tile.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <glm/common.hpp>

#include "engine/index/face_set.h"
#include "engine/index/indexes.h"
#include "engine/stats.h"
#include "engine/threads.h"

namespace vf {
namespace {

using detail::FaceSet;

// Depth cap whatever the options say: boxes stop halving long before float runs out of bits.
constexpr int kMaxDepthCap = 24;
// Projected leaf rectangles are widened by this many pixels to absorb rounding.
constexpr double kRectMarginPx = 1.0;

struct Node {
  glm::vec3 lo, hi;
  int32_t firstChild = -1;  // eight consecutive children; -1 for a leaf
  int32_t leaf = -1;        // index into the leaf face lists
};

struct Box {
  glm::vec3 lo, hi;
};

bool meets(const Box& a, const glm::vec3& lo, const glm::vec3& hi) {
  return a.lo.x <= hi.x && lo.x <= a.hi.x && a.lo.y <= hi.y && lo.y <= a.hi.y && a.lo.z <= hi.z &&
         lo.z <= a.hi.z;
}

class OctreeIndex final : public SpatialIndex {
 public:
  OctreeIndex(const TetMesh& mesh, const MeshTopology& topology, const OctreeOptions& options)
      : faceCount_(topology.faces.size()) {
    const Stopwatch watch;
    buildTree(mesh, std::max(1, options.leafCapacity),
              std::clamp(options.maxDepth, 0, kMaxDepthCap));
    assignFaces(mesh, topology);
    buildSeconds_ = watch.seconds();
  }

  void query(const ShaftQuery& q, std::vector<int32_t>& faces) const override {
    faces.clear();
    if (nodes_.empty()) return;
    FaceSet& found = scratch_.local();
    found.prepare(faceCount_);
    std::array<int32_t, 8 * (kMaxDepthCap + 1)> stack{};
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[stack[--top]];
      if (!projectsInto(node, q)) continue;
      if (node.firstChild >= 0) {
        for (int c = 0; c < 8; ++c) stack[top++] = node.firstChild + c;
        continue;
      }
      for (int32_t k = leafOffsets_[node.leaf]; k < leafOffsets_[node.leaf + 1]; ++k) {
        found.insert(leafFaces_[k]);
      }
    }
    found.drainInto(faces);
  }

  IndexStats stats() const override {
    IndexStats s;
    s.kind = "octree";
    s.buildSeconds = buildSeconds_;
    s.bytes = nodes_.capacity() * sizeof(Node) + leafOffsets_.capacity() * sizeof(int32_t) +
              leafFaces_.capacity() * sizeof(int32_t);
    s.depth = depth_;
    s.nodes = nodes_.size();
    s.leaves = leafOffsets_.empty() ? 0 : leafOffsets_.size() - 1;
    s.facesPerLeaf = s.leaves == 0
                         ? 0.0
                         : static_cast<double>(leafFaces_.size()) / static_cast<double>(s.leaves);
    return s;
  }

 private:
  void buildTree(const TetMesh& mesh, int leafCapacity, int maxDepth) {
    const std::size_t nv = mesh.vertexCount();
    if (nv == 0) return;
    Box root{mesh.positions[0], mesh.positions[0]};
    for (const glm::vec3& p : mesh.positions) {
      root.lo = glm::min(root.lo, p);
      root.hi = glm::max(root.hi, p);
    }
    std::vector<int32_t> order(nv);
    std::iota(order.begin(), order.end(), 0);
    struct Work {
      int32_t node;
      std::size_t begin, end;
      int depth;
    };
    nodes_.push_back(Node{root.lo, root.hi, -1, -1});
    std::vector<Work> work{{0, 0, nv, 0}};
    std::vector<int32_t> leafNodes;
    while (!work.empty()) {
      const Work w = work.back();
      work.pop_back();
      depth_ = std::max(depth_, w.depth);
      const glm::vec3 lo = nodes_[w.node].lo, hi = nodes_[w.node].hi;
      const bool flat = !(lo.x < hi.x || lo.y < hi.y || lo.z < hi.z);
      if (w.end - w.begin <= static_cast<std::size_t>(leafCapacity) || w.depth >= maxDepth ||
          flat) {
        nodes_[w.node].leaf = static_cast<int32_t>(leafNodes.size());
        leafNodes.push_back(w.node);
        continue;
      }
      const glm::vec3 mid = 0.5f * (lo + hi);
      auto childOf = [&](int32_t v) {
        const glm::vec3& p = mesh.positions[v];
        return (p.x >= mid.x ? 1 : 0) | (p.y >= mid.y ? 2 : 0) | (p.z >= mid.z ? 4 : 0);
      };
      // Counting sort of the node's vertices by child, stable so the build is deterministic.
      std::array<std::size_t, 9> start{};
      for (std::size_t k = w.begin; k < w.end; ++k) ++start[childOf(order[k]) + 1];
      for (int c = 0; c < 8; ++c) start[c + 1] += start[c];
      std::vector<int32_t> sorted(w.end - w.begin);
      std::array<std::size_t, 8> fill{};
      for (int c = 0; c < 8; ++c) fill[c] = start[c];
      for (std::size_t k = w.begin; k < w.end; ++k) sorted[fill[childOf(order[k])]++] = order[k];
      std::copy(sorted.begin(), sorted.end(), order.begin() + static_cast<std::ptrdiff_t>(w.begin));

      const auto first = static_cast<int32_t>(nodes_.size());
      nodes_[w.node].firstChild = first;
      for (int c = 0; c < 8; ++c) {
        Node child;
        child.lo = {(c & 1) ? mid.x : lo.x, (c & 2) ? mid.y : lo.y, (c & 4) ? mid.z : lo.z};
        child.hi = {(c & 1) ? hi.x : mid.x, (c & 2) ? hi.y : mid.y, (c & 4) ? hi.z : mid.z};
        nodes_.push_back(child);
      }
      for (int c = 7; c >= 0; --c) {
        work.push_back({first + c, w.begin + start[c], w.begin + start[c + 1], w.depth + 1});
      }
    }
    leafNodes_ = std::move(leafNodes);
  }

  // Leaves met by a face's bounding box, appended to out.
  void leavesOf(const Box& box, std::vector<int32_t>& out) const {
    std::array<int32_t, 8 * (kMaxDepthCap + 1)> stack{};
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[stack[--top]];
      if (!meets(box, node.lo, node.hi)) continue;
      if (node.firstChild < 0) {
        out.push_back(node.leaf);
        continue;
      }
      for (int c = 0; c < 8; ++c) stack[top++] = node.firstChild + c;
    }
  }

  void assignFaces(const TetMesh& mesh, const MeshTopology& topology) {
    const std::size_t leaves = leafNodes_.size();
    leafOffsets_.assign(leaves + 1, 0);
    if (nodes_.empty()) return;
    // Face-major (face, leaf) lists built in parallel per chunk, then transposed in face order.
    constexpr std::size_t kChunk = 4096;
    const std::size_t chunks = (faceCount_ + kChunk - 1) / kChunk;
    std::vector<std::vector<int32_t>> chunkLeaves(chunks), chunkCounts(chunks);
    oneapi::tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      std::vector<int32_t>& out = chunkLeaves[c];
      std::vector<int32_t>& counts = chunkCounts[c];
      for (std::size_t f = c * kChunk; f < std::min(faceCount_, (c + 1) * kChunk); ++f) {
        const TriFace& t = topology.faces[f];
        Box box{mesh.positions[t[0]], mesh.positions[t[0]]};
        for (int k = 1; k < 3; ++k) {
          box.lo = glm::min(box.lo, mesh.positions[t[k]]);
          box.hi = glm::max(box.hi, mesh.positions[t[k]]);
        }
        const std::size_t before = out.size();
        leavesOf(box, out);
        counts.push_back(static_cast<int32_t>(out.size() - before));
      }
    });
    for (const auto& out : chunkLeaves) {
      for (const int32_t leaf : out) ++leafOffsets_[leaf + 1];
    }
    for (std::size_t l = 0; l < leaves; ++l) leafOffsets_[l + 1] += leafOffsets_[l];
    leafFaces_.resize(static_cast<std::size_t>(leafOffsets_[leaves]));
    std::vector<int32_t> fill(leafOffsets_.begin(), leafOffsets_.end() - 1);
    for (std::size_t c = 0; c < chunks; ++c) {
      std::size_t k = 0;
      for (std::size_t i = 0; i < chunkCounts[c].size(); ++i) {
        const auto f = static_cast<int32_t>(c * kChunk + i);
        for (int32_t n = 0; n < chunkCounts[c][i]; ++n) leafFaces_[fill[chunkLeaves[c][k++]]++] = f;
      }
    }
  }

  // Whether the node's box can project into the tile; conservative near and behind the eye.
  bool projectsInto(const Node& node, const ShaftQuery& q) const {
    const View& view = q.view;
    double minX = std::numeric_limits<double>::infinity(), maxX = -minX;
    double minY = minX, maxY = -minX;
    bool allBehindNear = true;
    bool unbounded = false;
    for (int c = 0; c < 8; ++c) {
      const glm::dvec3 p((c & 1) ? node.hi.x : node.lo.x, (c & 2) ? node.hi.y : node.lo.y,
                         (c & 4) ? node.hi.z : node.lo.z);
      const double z = view.depth(p);
      allBehindNear = allBehindNear && z < view.nearDepth();
      if (!view.parallel() && !(z > 0.0)) {
        unbounded = true;
        continue;
      }
      const glm::dvec2 s = view.project(p);
      minX = std::min(minX, s.x);
      maxX = std::max(maxX, s.x);
      minY = std::min(minY, s.y);
      maxY = std::max(maxY, s.y);
    }
    if (allBehindNear) return false;  // every point of it is cut away by the near plane
    if (unbounded) return true;       // straddles the eye plane: may project anywhere
    return minX - kRectMarginPx < q.tile.x1 && q.tile.x0 < maxX + kRectMarginPx &&
           minY - kRectMarginPx < q.tile.y1 && q.tile.y0 < maxY + kRectMarginPx;
  }

  std::size_t faceCount_;
  std::vector<Node> nodes_;
  std::vector<int32_t> leafNodes_;
  std::vector<int32_t> leafOffsets_;
  std::vector<int32_t> leafFaces_;
  int depth_ = 0;
  double buildSeconds_ = 0;
  // Per-thread bitmap over faces for the union of leaf lists (cleared after each query).
  mutable PerThread<FaceSet> scratch_;  // empty between queries
};

}  // namespace

std::unique_ptr<SpatialIndex> makeOctreeIndex(const TetMesh& mesh, const MeshTopology& topology,
                                              const OctreeOptions& options) {
  return std::make_unique<OctreeIndex>(mesh, topology, options);
}

}  // namespace vf
