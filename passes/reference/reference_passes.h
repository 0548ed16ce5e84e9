#pragma once
// The passes of the reference renderer (passes/reference/README.md): face binning, eye location,
// ray tracing. Each is a pure function of the mesh, the view and its own inputs.
#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/camera.h"
#include "engine/image.h"
#include "engine/integrator.h"
#include "engine/mesh.h"

namespace vf::detail {

// The view-independent data the passes read, in double precision.
struct ReferenceMesh {
  std::vector<glm::dvec3> positions;
  std::vector<double> scalars;
  const TetMesh* mesh = nullptr;
  const MeshTopology* topology = nullptr;
  glm::dvec3 boundsLo{0.0}, boundsHi{0.0};
};

// Faces by screen bin (bins of binSizePx^2 pixels), plus the faces every pixel must test: in a
// perspective view those that reach behind the eye, whose projection is unbounded.
struct FaceBins {
  int binSizePx = 8;
  int binsX = 0, binsY = 0;
  std::vector<int64_t> offsets;  // CSR, binsX * binsY + 1 entries
  std::vector<int32_t> faces;
  std::vector<int32_t> everywhere;
};

// Face setup: screen bounds of every face, binned. Faces that no pixel ray can reach (outside
// the image, or wholly behind the eye of a perspective view) are dropped.
FaceBins binFaces(const ReferenceMesh& mesh, const View& view, int binSizePx);

// The cells that contain the eye of a perspective view (closed cells, so an eye on a face lists
// both sides), with the scalar at the eye in each. Empty when the eye is outside the mesh or the
// view is parallel (parallel rays are whole lines, so no start cell is needed).
struct EyeCells {
  std::vector<int32_t> cells;
  std::vector<double> scalars;
};
EyeCells locateEye(const ReferenceMesh& mesh, const View& view);

// Per-thread reusable scratch and counters of the trace pass.
struct TraceScratch {
  struct Hit {
    double t;
    double scalar;
    int32_t face;
  };
  std::vector<Hit> hits;
  std::vector<int32_t> cells;  // cells reached along faces that hold the ray
  int64_t intersections = 0;
  int64_t segments = 0;
  double busySeconds = 0.0;
  int worker = -1;
};

struct TraceContext {
  const ReferenceMesh* mesh;
  const View* view;
  const FaceBins* bins;
  const EyeCells* eye;
  const Integrator* integrator;
  double tieTolerance;  // hits closer in depth than this are one tie group (world units of t)
};

// Traces every pixel of one bin into image (pixels of other bins are untouched).
void traceBin(const TraceContext& context, int binX, int binY, TraceScratch& scratch, Image& image);

}  // namespace vf::detail
