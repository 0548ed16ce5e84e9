#pragma once
// Shared by the stability tests (header only: every *_test.cpp is its own executable). Every
// method is run on scenes built in code and judged against closed forms computed from the rays.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "datasets/scene_loader.h"
#include "engine/error.h"
#include "engine/renderer.h"
#include "passes/render_methods.h"
#include "tests/support/geometry.h"

namespace vf::stability {

// One way of rendering a mesh: a method with its index.
struct MeshMethod {
  std::string name;
  RenderOptions options;
};

// gtest prints parameters of failed tests with this instead of their bytes.
inline void PrintTo(const MeshMethod& method, std::ostream* out) {
  *out << method.name;
}

inline std::vector<MeshMethod> meshMethods() {
  std::vector<MeshMethod> out;
  auto add = [&](const char* name, MethodKind method, IndexKind index) {
    RenderOptions o;
    o.method = method;
    o.index.kind = index;
    o.tiles.tilesX = o.tiles.tilesY =
        2;  // small images: a few tiles still exercise the tile borders
    out.push_back({name, o});
  };
  add("zsweep_octree", MethodKind::ZSweep, IndexKind::Octree);
  add("zsweep_none", MethodKind::ZSweep, IndexKind::None);
  add("zsweep_bvh", MethodKind::ZSweep, IndexKind::Bvh);
  add("raycast", MethodKind::Raycast, IndexKind::Octree);
  add("reference", MethodKind::Reference, IndexKind::Octree);
  return out;
}

inline std::string methodName(const ::testing::TestParamInfo<MeshMethod>& info) {
  return info.param.name;
}

inline SceneData meshScene(TetMesh mesh, const TransferFunction& tf) {
  SceneData data;
  auto shared = std::make_shared<const TetMesh>(std::move(mesh));
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*shared));
  data.scalars = &shared->fields[0];
  data.bounds = meshBounds(*shared);
  data.mesh = shared;
  data.transferFunction = tf;
  return data;
}

struct Rendered {
  Image image;
  RunStats stats;
};

// The frame, or nullopt when the method (e.g. an index still being written) is not built.
inline std::optional<Rendered> tryRender(const SceneData& data, const RenderOptions& options,
                                         const Camera& camera, int widthPx, int heightPx) {
  Rendered out;
  std::unique_ptr<Renderer> renderer;
  try {
    renderer = makeRenderer(data, options, out.stats);
  } catch (const UsageError& e) {
    if (std::string(e.what()).find("not built") != std::string::npos) return std::nullopt;
    throw;
  }
  out.image = renderer->renderFrame(View(camera, widthPx, heightPx), out.stats);
  return out;
}

#define VF_RENDER_OR_SKIP(var, data, options, camera, w, h)                     \
  auto var##Opt = ::vf::stability::tryRender(data, options, camera, w, h);      \
  if (!var##Opt)                                                                \
    GTEST_SKIP() << "method not built: " << toString((options).method) << " / " \
                 << toString((options).index.kind);                             \
  const ::vf::stability::Rendered& var = *var##Opt

inline int nonFiniteCount(const Image& image) {
  int n = 0;
  for (const auto& p : image.pixels) {
    for (int c = 0; c < 4; ++c) n += std::isfinite(p[c]) ? 0 : 1;
  }
  return n;
}

using test::boxInterval;

// World length of the ray inside the box, beyond view depth tMin.
inline double boxChord(const Ray& ray, glm::dvec3 lo, glm::dvec3 hi, double tMin) {
  const auto [t0, t1] = boxInterval(ray, lo, hi, tMin);
  return std::max(0.0, t1 - t0) * glm::length(ray.direction);
}

struct Box {
  glm::dvec3 lo, hi;
};

// Summed chord over disjoint boxes.
inline double chordThrough(const Ray& ray, const std::vector<Box>& boxes, double tMin) {
  double sum = 0.0;
  for (const Box& b : boxes) sum += boxChord(ray, b.lo, b.hi, tMin);
  return sum;
}

// A pixel whose ray runs along a silhouette (the chord jumps under a 1e-6 px shift) has no single
// right answer: methods may legitimately count the grazing face in or out. Elsewhere the chord
// changes by at most ~1e-7 of itself under that shift (it varies by < 0.1 of itself per pixel
// in these views), far below the 1e-4 jump threshold.
inline bool onSilhouette(const View& view, int x, int y, const std::vector<Box>& boxes,
                         double tMin) {
  constexpr double kShiftPx = 1e-6;
  constexpr double kJump = 1e-4;
  const double centre = chordThrough(view.pixelRay(x, y), boxes, tMin);
  for (const auto& [dx, dy] : {std::pair{kShiftPx, 0.0}, std::pair{-kShiftPx, 0.0},
                               std::pair{0.0, kShiftPx}, std::pair{0.0, -kShiftPx}}) {
    const double shifted = chordThrough(view.rayAt(x + 0.5 + dx, y + 0.5 + dy), boxes, tMin);
    if (std::abs(shifted - centre) > kJump * std::max(1.0, centre)) return true;
  }
  return false;
}

// Constant color C and extinction tau over length L: alpha = 1 - exp(-tau L), rgb = C alpha.
inline glm::dvec4 constantSegment(glm::dvec3 color, double tau, double length) {
  const double alpha = -std::expm1(-tau * length);
  return {color * alpha, alpha};
}

struct Comparison {
  double maxError = 0.0;
  int checked = 0;
  int silhouette = 0;
  std::string worst;
};

// Every pixel against want(ray length), skipping silhouette pixels.
template <class Want>
Comparison compareToChords(const Image& image, const View& view, const std::vector<Box>& boxes,
                           double tMin, Want want) {
  Comparison c;
  for (int y = 0; y < view.heightPx(); ++y) {
    for (int x = 0; x < view.widthPx(); ++x) {
      if (onSilhouette(view, x, y, boxes, tMin)) {
        ++c.silhouette;
        continue;
      }
      const double length = chordThrough(view.pixelRay(x, y), boxes, tMin);
      const glm::dvec4 w = want(length);
      const glm::vec4 got = image.at(x, y);
      ++c.checked;
      for (int ch = 0; ch < 4; ++ch) {
        const double e = std::abs(static_cast<double>(got[ch]) - w[ch]);
        if (!(e <= c.maxError)) {
          c.maxError = std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
          c.worst = "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") channel " +
                    std::to_string(ch) + " got " + std::to_string(got[ch]) + " want " +
                    std::to_string(w[ch]) + " (chord " + std::to_string(length) + ")";
        }
      }
    }
  }
  return c;
}

inline Camera lookAt(glm::dvec3 eye, glm::dvec3 focal, glm::dvec3 up = {0, 1, 0}) {
  Camera c;
  c.position = eye;
  c.focalPoint = focal;
  c.viewUp = up;
  return c;
}

inline Camera parallelAt(glm::dvec3 eye, glm::dvec3 focal, double scale,
                         glm::dvec3 up = {0, 1, 0}) {
  Camera c = lookAt(eye, focal, up);
  c.parallelProjection = true;
  c.parallelScale = scale;
  return c;
}

// Concatenates b's vertices, tets and first field after a's.
inline TetMesh merge(const TetMesh& a, const TetMesh& b) {
  TetMesh out = a;
  const auto offset = static_cast<int32_t>(a.positions.size());
  out.positions.insert(out.positions.end(), b.positions.begin(), b.positions.end());
  out.fields[0].values.insert(out.fields[0].values.end(), b.fields[0].values.begin(),
                              b.fields[0].values.end());
  for (Tet t : b.tets)
    out.tets.push_back({t[0] + offset, t[1] + offset, t[2] + offset, t[3] + offset});
  return out;
}

}  // namespace vf::stability
