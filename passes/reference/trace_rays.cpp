// The trace pass: per pixel, every ray-face intersection, sorted by depth and grouped into ties;
// the interval between two consecutive groups is integrated in the cell that has a face in both
// (DESIGN.md "Accuracy"; passes/reference/README.md explains why this loses and doubles nothing).
#include <algorithm>
#include <limits>
#include <vector>

#include <glm/geometric.hpp>

#include "engine/integrators/tf_pieces.h"
#include "passes/reference/ray_face.h"
#include "passes/reference/reference_passes.h"

namespace vf::detail {
namespace {

using Hit = TraceScratch::Hit;

bool bounds(const MeshTopology& topology, int32_t face, int32_t cell) {
  const auto& cells = topology.faceCells[face];
  return cells[0] == cell || cells[1] == cell;
}

// The first cell (in sorted hit order) bounded by a face of group P and a face of group Q, as
// indices of the two hits; false when the interval between them is empty space.
bool sharedCell(const MeshTopology& topology, const Hit* p, int pCount, const Hit* q, int qCount,
                int& pIndex, int& qIndex) {
  for (int i = 0; i < pCount; ++i) {
    const auto& cells = topology.faceCells[p[i].face];
    for (int j = 0; j < qCount; ++j) {
      for (int32_t cell : cells) {
        if (cell >= 0 && bounds(topology, q[j].face, cell)) {
          pIndex = i;
          qIndex = j;
          return true;
        }
      }
    }
  }
  return false;
}

// Whether a cell reachable from seed through faces whose plane holds the ray (faceHoldsRay) is
// bounded by a face of group Q; qIndex is then that hit. A tet meets the plane of one of its
// faces in that face, so when the ray lies in a face both of its cells meet the ray in the same
// segment, and so does every cell reached: the interval between two groups on that segment lies
// in the seed and in the cell found. This bridges a ray running along faces or edges whose
// rounded edge functions put it on one side of the face at one end and on the other at the
// other end. The cells reached stay around the segment (each meets the ray in it).
bool reachesThroughRayPlane(const ReferenceMesh& mesh, const RayShear& shear, int32_t seed,
                            const Hit* q, int qCount, int& qIndex, std::vector<int32_t>& cells) {
  const MeshTopology& topology = *mesh.topology;
  cells.assign(1, seed);
  for (std::size_t k = 0; k < cells.size(); ++k) {
    for (const int32_t face : topology.cellFaces[cells[k]]) {
      const auto& faceCells = topology.faceCells[face];
      const int32_t other = faceCells[0] == cells[k] ? faceCells[1] : faceCells[0];
      if (other < 0 || std::find(cells.begin(), cells.end(), other) != cells.end()) continue;
      const TriFace& f = topology.faces[face];
      if (!faceHoldsRay(shear, mesh.positions[f[0]], mesh.positions[f[1]], mesh.positions[f[2]])) {
        continue;
      }
      for (int j = 0; j < qCount; ++j) {
        if (bounds(topology, q[j].face, other)) {
          qIndex = j;
          return true;
        }
      }
      cells.push_back(other);
    }
  }
  return false;
}

// The largest view depth of a vertex of the cells bounded by the faces of a group: a later hit
// on a face of one of those cells cannot lie beyond it.
double farthestDepth(const ReferenceMesh& mesh, const View& view, const Hit* group, int count) {
  double far = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < count; ++i) {
    for (int32_t cell : mesh.topology->faceCells[group[i].face]) {
      if (cell < 0) continue;
      for (int32_t v : mesh.mesh->tets[cell]) far = std::max(far, view.depth(mesh.positions[v]));
    }
  }
  return far;
}

struct PixelIntegrator {
  const Integrator& integrator;
  double nearDepth;
  double lengthPerDepth;
  glm::dvec4 color{0.0};
  int64_t segments = 0;

  // The interval from depth t0 (scalar s0) to t1 (scalar s1) inside one cell, clipped to the
  // near depth (the scalar is linear along it, so the clipped end is interpolated).
  void add(double t0, double s0, double t1, double s1) {
    if (!(t1 > nearDepth) || !(t1 > t0)) return;
    if (t0 < nearDepth) {
      s0 += (s1 - s0) * (nearDepth - t0) / (t1 - t0);
      t0 = nearDepth;
    }
    const double length = (t1 - t0) * lengthPerDepth;
    if (!(length > 0.0)) return;
    compositeUnder(color, integrator.integrate(s0, s1, length));
    ++segments;
  }
};

}  // namespace

void traceBin(const TraceContext& context, int binX, int binY, TraceScratch& scratch,
              Image& image) {
  const ReferenceMesh& mesh = *context.mesh;
  const MeshTopology& topology = *mesh.topology;
  const View& view = *context.view;
  const FaceBins& bins = *context.bins;
  const EyeCells& eye = *context.eye;
  const bool parallel = view.parallel();
  const std::size_t bin = static_cast<std::size_t>(binY) * bins.binsX + binX;
  const int32_t* binFaces = bins.faces.data() + bins.offsets[bin];
  const int64_t binFaceCount = bins.offsets[bin + 1] - bins.offsets[bin];
  if (binFaceCount == 0 && bins.everywhere.empty() && eye.cells.empty()) return;

  const int x0 = binX * bins.binSizePx;
  const int y0 = binY * bins.binSizePx;
  const int x1 = std::min(view.widthPx(), x0 + bins.binSizePx);
  const int y1 = std::min(view.heightPx(), y0 + bins.binSizePx);
  std::vector<Hit>& hits = scratch.hits;

  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const Ray ray = view.pixelRay(x, y);
      const RayShear shear = makeRayShear(ray.origin, ray.direction);
      hits.clear();
      auto test = [&](int32_t f) {
        const TriFace& face = topology.faces[f];
        FaceHit h;
        if (!intersectFace(shear, mesh.positions[face[0]], mesh.positions[face[1]],
                           mesh.positions[face[2]], h)) {
          return;
        }
        // A perspective ray starts at the eye; a parallel ray is a whole line, so that a camera
        // inside the mesh knows the cell it stands in (the near depth clips later).
        if (!parallel && !(h.t > 0.0)) return;
        const double s = h.w0 * mesh.scalars[face[0]] + h.w1 * mesh.scalars[face[1]] +
                         h.w2 * mesh.scalars[face[2]];
        hits.push_back({h.t, s, f});
      };
      for (int64_t k = 0; k < binFaceCount; ++k) test(binFaces[k]);
      for (int32_t f : bins.everywhere) test(f);
      scratch.intersections += static_cast<int64_t>(hits.size());
      if (hits.empty()) continue;
      std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) {
        return a.t < b.t || (a.t == b.t && a.face < b.face);
      });

      PixelIntegrator pixel{*context.integrator, view.nearDepth(), glm::length(ray.direction)};
      const int count = static_cast<int>(hits.size());
      // Groups are maximal runs whose consecutive depths differ by at most the tie tolerance:
      // faces through one edge or vertex, which rounding spreads over a few ulp.
      auto groupEnd = [&](int start) {
        int end = start + 1;
        while (end < count && hits[end].t - hits[end - 1].t <= context.tieTolerance) ++end;
        return end;
      };
      int start = 0;
      if (!eye.cells.empty()) {
        // Faces through the eye (an eye on a face, edge or vertex) are hit at depth 0 up to
        // rounding, with either sign, so those left (t > 0) are no group of their own: they
        // join the eye's, whose cells are the eye cells and the cells of those faces. The
        // interval from the eye to the first group beyond lies in one of those cells that a
        // face of that group bounds; any such cell holds the whole interval (it is convex and
        // holds both ends), so the first found is right.
        int first = 0;
        while (first < count && hits[first].t <= context.tieTolerance) ++first;
        if (first < count) {
          const int firstEnd = groupEnd(first);
          bool done = false;
          for (int j = first; j < firstEnd && !done; ++j) {
            for (std::size_t k = 0; k < eye.cells.size() && !done; ++k) {
              if (bounds(topology, hits[j].face, eye.cells[k])) {
                pixel.add(0.0, eye.scalars[k], hits[j].t, hits[j].scalar);
                done = true;
              }
            }
            for (int i = 0; i < first && !done; ++i) {
              for (int32_t cell : topology.faceCells[hits[i].face]) {
                if (!done && cell >= 0 && bounds(topology, hits[j].face, cell)) {
                  pixel.add(hits[i].t, hits[i].scalar, hits[j].t, hits[j].scalar);
                  done = true;
                }
              }
            }
          }
          // The ray leaves the eye along a face or an edge: the cell that a face of the first
          // group bounds lies across faces that hold the ray.
          int q = 0;
          for (std::size_t k = 0; k < eye.cells.size() && !done; ++k) {
            if (reachesThroughRayPlane(mesh, shear, eye.cells[k], &hits[first], firstEnd - first, q,
                                       scratch.cells)) {
              pixel.add(0.0, eye.scalars[k], hits[first + q].t, hits[first + q].scalar);
              done = true;
            }
          }
          for (int i = 0; i < first && !done; ++i) {
            for (int32_t cell : topology.faceCells[hits[i].face]) {
              if (!done && cell >= 0 &&
                  reachesThroughRayPlane(mesh, shear, cell, &hits[first], firstEnd - first, q,
                                         scratch.cells)) {
                pixel.add(hits[i].t, hits[i].scalar, hits[first + q].t, hits[first + q].scalar);
                done = true;
              }
            }
          }
        }
        start = first;
      }
      int end = start < count ? groupEnd(start) : count;
      // The interval from group [start, end) to group [end, nextEnd) along faces holding the ray.
      auto bridgeThroughRayPlane = [&](int groupStart, int nextEnd) {
        for (int i = start; i < groupStart; ++i) {
          for (int32_t cell : topology.faceCells[hits[i].face]) {
            int q = 0;
            if (cell >= 0 && reachesThroughRayPlane(mesh, shear, cell, &hits[groupStart],
                                                    nextEnd - groupStart, q, scratch.cells)) {
              pixel.add(hits[i].t, hits[i].scalar, hits[groupStart + q].t,
                        hits[groupStart + q].scalar);
              return true;
            }
          }
        }
        return false;
      };
      while (end < count && pixel.color.a < 1.0) {
        const int nextEnd = groupEnd(end);
        int p = 0;
        int q = 0;
        if (sharedCell(topology, &hits[start], end - start, &hits[end], nextEnd - end, p, q)) {
          const Hit& a = hits[start + p];
          const Hit& b = hits[end + q];
          pixel.add(a.t, a.scalar, b.t, b.scalar);
          start = end;
          end = nextEnd;
          continue;
        }
        if (bridgeThroughRayPlane(end, nextEnd)) {
          start = end;
          end = nextEnd;
          continue;
        }
        // No cell spans to the next group: empty space, or faces of other cells lying inside a
        // cell of this group (a zero-volume or overlapping cell of a non-conforming mesh). The
        // cell then runs on to the first later group bounding it, as in the ZSWEEP walk; no such
        // group lies beyond the cells' farthest vertex, which bounds the search.
        const double farDepth =
            farthestDepth(mesh, view, &hits[start], end - start) + context.tieTolerance;
        int later = nextEnd;
        bool found = false;
        while (later < count && hits[later].t <= farDepth) {
          const int laterEnd = groupEnd(later);
          if (sharedCell(topology, &hits[start], end - start, &hits[later], laterEnd - later, p,
                         q)) {
            const Hit& a = hits[start + p];
            const Hit& b = hits[later + q];
            pixel.add(a.t, a.scalar, b.t, b.scalar);
            start = later;
            end = laterEnd;
            found = true;
            break;
          }
          later = laterEnd;
        }
        if (!found) {
          start = end;
          end = nextEnd;
        }
      }
      scratch.segments += pixel.segments;
      image.at(x, y) = glm::vec4(pixel.color);
    }
  }
}

}  // namespace vf::detail
