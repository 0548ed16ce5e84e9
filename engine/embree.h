#pragma once
// The Embree 3 boundary. engine/embree.cpp is the only file that includes Embree; nothing declared
// here exposes an Embree type, so the rest of volflow never sees <embree3/rtcore.h>.
//
// Contents: a device (errors that Embree reports through its error callback are raised as
// EmbreeError by the wrapper call that caused them), and a triangle scene over the unique faces of
// a tetrahedral mesh with an all-hits ray query, and the rtcBuildBVH face hierarchy behind the
// `bvh` spatial index (buildFaceBvh), built on the same device.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/error.h"
#include "engine/mesh.h"
#include "engine/render_options.h"

namespace vf {

// An error Embree reported (invalid argument, out of memory, unsupported CPU, ...). It is a
// DataError so that the `volflow` command reports it like any other failure of the input.
class EmbreeError : public DataError {
 public:
  using DataError::DataError;
};

// One Embree device: shared by everything built on it, cheap to copy (shared ownership).
// Thread safe: queries and builds may run on many threads at once.
class EmbreeDevice {
 public:
  // config is Embree's device configuration string ("" for the defaults, e.g. "isa=avx2").
  // Throws EmbreeError when Embree refuses the configuration.
  explicit EmbreeDevice(const std::string& config = "");

  // Embree's version number, e.g. 31305 for 3.13.5.
  long long version() const;
  // Raw Embree device property by its numeric RTCDeviceProperty id; throws EmbreeError for an
  // id Embree does not know (exposed for diagnostics and for testing the error route).
  long long property(int propertyId) const;
  // Bytes Embree currently holds on this device (all scenes and builders).
  std::size_t allocatedBytes() const;

  struct Impl;  // defined in embree.cpp only
  const std::shared_ptr<Impl>& impl() const { return impl_; }

 private:
  std::shared_ptr<Impl> impl_;
};

// One ray for the face scene, in single precision, with hits sought for tNear < t <= tFar.
struct FaceRay {
  glm::vec3 origin{0.0f};
  glm::vec3 direction{0.0f, 0.0f, 1.0f};  // need not be normalized; t is in its units
  float tNear = 0.0f;
  float tFar = 0.0f;
};

// A ray-face hit: the point is origin + t * direction = (1 - u - v) p0 + u p1 + v p2, where
// p0, p1, p2 are the face's vertices in MeshTopology::faces order.
struct FaceHit {
  float t;
  int32_t face;
  float u;
  float v;
};

// The unique faces of a tetrahedral mesh as an Embree triangle scene in robust (watertight) mode.
// Immutable after construction; queries are thread safe (each caller owns its hit vectors).
class EmbreeFaceScene {
 public:
  // Largest number of rays one packet query takes.
  static constexpr std::size_t kMaxPacketRays = 16;

  // Builds the scene in parallel (with the calling arena's threads). Low quality is Embree's
  // fast build, medium its binned SAH, high adds spatial splits.
  EmbreeFaceScene(const EmbreeDevice& device, const TetMesh& mesh, const MeshTopology& topology,
                  BvhQuality quality);
  ~EmbreeFaceScene();
  EmbreeFaceScene(const EmbreeFaceScene&) = delete;
  EmbreeFaceScene& operator=(const EmbreeFaceScene&) = delete;

  // Every face the ray meets in (tNear, tFar], each face once, sorted by t then face id. A ray
  // through a shared edge or vertex meets every face that Embree's watertight test reports there
  // (at least one of the faces sharing the edge). Replaces the contents of hits.
  void allHits(const FaceRay& ray, std::vector<FaceHit>& hits) const;
  // The same for up to kMaxPacketRays rays traced together as one coherent packet;
  // hits[i] receives the hits of rays[i]. hits.size() must equal rays.size().
  void allHits(std::span<const FaceRay> rays, std::span<std::vector<FaceHit>> hits) const;

  std::size_t faceCount() const { return faceCount_; }
  double buildSeconds() const { return buildSeconds_; }
  // Bytes Embree allocated for this scene (measured on the device while building).
  std::size_t bytes() const { return bytes_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t faceCount_ = 0;
  double buildSeconds_ = 0.0;
  std::size_t bytes_ = 0;
  bool mayRepeatHits_ = false;  // spatial splits let Embree report one face more than once
};

// How buildFaceBvh builds: Embree's quality (low: Morton, medium: binned SAH, high: binned SAH
// with spatial splits, which may list a face in several leaves) and the tree's shape.
// The defaults suit the tile query: listing a face costs a bit in a bitmap, much less than a
// node's shaft test, so leaves are large (measured in bench/index_bench.cpp on SPX x64).
struct FaceBvhOptions {
  BvhQuality quality = BvhQuality::Medium;
  int maxLeafSize = 32;        // faces per leaf, 1..32 (Embree's RTC_BUILD_MAX_PRIMITIVES_PER_LEAF)
  int minLeafSize = 16;        // nodes of at most this many faces become leaves
  int maxBranchingFactor = 4;  // children per inner node, 2..8
  // SAH cost of listing one face in a leaf, relative to testing one node's box.
  float faceCost = 0.25f;
};

// A bounding volume hierarchy over the faces of a tetrahedral mesh, built by Embree's
// rtcBuildBVH with volflow's own node and leaf callbacks, then flattened into plain arrays.
// Node 0 is the root; an inner node's children are consecutive. Every point of a face lies in
// the box of some leaf that lists the face, and every node's box contains its children's boxes.
struct FaceBvh {
  struct Node {
    glm::vec3 lo{0.0f}, hi{0.0f};
    int32_t first = 0;   // inner: index of the first child; leaf: offset into faces
    uint16_t count = 0;  // inner: number of children; leaf: number of faces
    bool leaf = true;
  };
  std::vector<Node> nodes;     // empty for a mesh without faces
  std::vector<int32_t> faces;  // face ids, leaf by leaf
  int depth = 0;               // edges from the root to the deepest leaf
  std::size_t leaves = 0;
  std::size_t builderBytes = 0;  // bytes Embree held for the built tree before flattening
  bool mayRepeatFaces = false;   // spatial splits: a face may be listed by several leaves
};

// Builds the hierarchy over the faces' bounding boxes in parallel (with the calling arena's
// threads). Throws UsageError for options out of range and EmbreeError when Embree fails.
FaceBvh buildFaceBvh(const EmbreeDevice& device, const TetMesh& mesh, const MeshTopology& topology,
                     const FaceBvhOptions& options);

}  // namespace vf
