#include "engine/embree.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <limits>
#include <mutex>
#include <new>
#include <thread>
#include <unordered_map>
#include <utility>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_reduce.h>
#include <glm/common.hpp>

#include "engine/stats.h"

namespace vf {
namespace {

const char* errorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "unrecognized error code";
}

RTCBuildQuality toEmbree(BvhQuality quality) {
  switch (quality) {
    case BvhQuality::Low:
      return RTC_BUILD_QUALITY_LOW;
    case BvhQuality::Medium:
      return RTC_BUILD_QUALITY_MEDIUM;
    case BvhQuality::High:
      return RTC_BUILD_QUALITY_HIGH;
  }
  throw UsageError("unknown BVH build quality");
}

}  // namespace

// Embree keeps one error code per thread; the callback runs on the thread of the failing call,
// so messages are kept per thread too until that call's wrapper raises them.
struct EmbreeDevice::Impl {
  RTCDevice device = nullptr;
  std::atomic<long long> allocatedBytes{0};
  std::mutex mutex;
  std::unordered_map<std::thread::id, std::string> pendingMessages;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (device != nullptr) rtcReleaseDevice(device);
  }

  // Throws the error Embree reported on this thread since the last check, naming the call.
  void check(const char* call) {
    const RTCError code = rtcGetDeviceError(device);
    std::string message;
    {
      std::lock_guard lock(mutex);
      const auto it = pendingMessages.find(std::this_thread::get_id());
      if (it != pendingMessages.end()) {
        message = std::move(it->second);
        pendingMessages.erase(it);
      }
    }
    if (code == RTC_ERROR_NONE && message.empty()) return;
    if (message.empty()) message = errorName(code);
    throw EmbreeError(std::string("embree: ") + call + ": " + message);
  }
};

namespace {

void recordError(void* user, RTCError code, const char* text) {
  auto* impl = static_cast<EmbreeDevice::Impl*>(user);
  std::lock_guard lock(impl->mutex);
  std::string& slot = impl->pendingMessages[std::this_thread::get_id()];
  // The first error of a call is the cause; later ones are consequences.
  if (slot.empty()) slot = std::string(errorName(code)) + " (" + (text ? text : "") + ")";
}

bool trackMemory(void* user, ssize_t bytes, bool /*post*/) {
  static_cast<EmbreeDevice::Impl*>(user)->allocatedBytes += static_cast<long long>(bytes);
  return true;
}

}  // namespace

EmbreeDevice::EmbreeDevice(const std::string& config) : impl_(std::make_shared<Impl>()) {
  impl_->device = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (impl_->device == nullptr) {
    throw EmbreeError("embree: cannot create a device with config '" + config +
                      "': " + errorName(rtcGetDeviceError(nullptr)));
  }
  rtcSetDeviceErrorFunction(impl_->device, recordError, impl_.get());
  rtcSetDeviceMemoryMonitorFunction(impl_->device, trackMemory, impl_.get());
}

long long EmbreeDevice::version() const {
  return property(RTC_DEVICE_PROPERTY_VERSION);
}

long long EmbreeDevice::property(int propertyId) const {
  const ssize_t value =
      rtcGetDeviceProperty(impl_->device, static_cast<RTCDeviceProperty>(propertyId));
  impl_->check("rtcGetDeviceProperty");
  return static_cast<long long>(value);
}

std::size_t EmbreeDevice::allocatedBytes() const {
  return static_cast<std::size_t>(std::max(0LL, impl_->allocatedBytes.load()));
}

namespace {

// The filter callback reaches the caller's hit vectors through the context: Embree hands the
// filter the context pointer it was given, and the base is this struct's first member.
struct HitContext {
  RTCIntersectContext base;
  std::vector<FaceHit>* sinks;  // indexed by ray id
};
static_assert(std::is_standard_layout_v<HitContext>);

// Records every hit and rejects it, so that one traversal visits all faces along the ray.
void collectHits(const RTCFilterFunctionNArguments* args) {
  const auto* context = reinterpret_cast<const HitContext*>(args->context);
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] == 0) continue;
    const unsigned id = RTCRayN_id(args->ray, n, i);
    context->sinks[id].push_back(FaceHit{RTCRayN_tfar(args->ray, n, i),
                                         static_cast<int32_t>(RTCHitN_primID(args->hit, n, i)),
                                         RTCHitN_u(args->hit, n, i), RTCHitN_v(args->hit, n, i)});
    args->valid[i] = 0;
  }
}

inline bool hitBefore(const FaceHit& a, const FaceHit& b) {
  return a.t < b.t || (a.t == b.t && a.face < b.face);
}

// Hits arrive in traversal order, which is nearly front to back: insertion sort is close to
// linear then, and falls back to std::sort if the order turns out to be poor.
void sortHits(std::vector<FaceHit>& hits, bool mayRepeat) {
  const auto before = [](const FaceHit& a, const FaceHit& b) { return hitBefore(a, b); };
  if (mayRepeat) {
    // A face referenced from several leaves is reported once per leaf, always with the same t.
    std::sort(hits.begin(), hits.end(), [](const FaceHit& a, const FaceHit& b) {
      return a.face < b.face || (a.face == b.face && a.t < b.t);
    });
    hits.erase(std::unique(hits.begin(), hits.end(),
                           [](const FaceHit& a, const FaceHit& b) { return a.face == b.face; }),
               hits.end());
    std::sort(hits.begin(), hits.end(), before);
    return;
  }
  // Moves allowed per hit before the order counts as poor.
  constexpr std::size_t kMovesPerHit = 8;
  std::size_t moves = 0;
  const std::size_t moveLimit = kMovesPerHit * hits.size();
  for (std::size_t i = 1; i < hits.size(); ++i) {
    const FaceHit h = hits[i];
    std::size_t j = i;
    while (j > 0 && hitBefore(h, hits[j - 1])) {
      hits[j] = hits[j - 1];
      --j;
    }
    hits[j] = h;
    moves += i - j;
    if (moves > moveLimit) {
      std::sort(hits.begin(), hits.end(), before);
      return;
    }
  }
}

}  // namespace

struct EmbreeFaceScene::Impl {
  std::shared_ptr<EmbreeDevice::Impl> device;
  RTCScene scene = nullptr;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }
};

EmbreeFaceScene::EmbreeFaceScene(const EmbreeDevice& device, const TetMesh& mesh,
                                 const MeshTopology& topology, BvhQuality quality)
    : impl_(std::make_unique<Impl>()),
      faceCount_(topology.faces.size()),
      mayRepeatHits_(quality == BvhQuality::High) {
  const Stopwatch watch;
  Impl& s = *impl_;
  s.device = device.impl();
  EmbreeDevice::Impl& dev = *s.device;
  const long long bytesBefore = dev.allocatedBytes.load();
  const RTCBuildQuality buildQuality = toEmbree(quality);

  s.scene = rtcNewScene(dev.device);
  dev.check("rtcNewScene");
  rtcSetSceneFlags(s.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(s.scene, buildQuality);
  dev.check("rtcSetSceneBuildQuality");

  RTCGeometry geometry = rtcNewGeometry(dev.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  dev.check("rtcNewGeometry");
  // Embree owns copies of both buffers: its own allocation pads the vertex buffer as its SIMD
  // loads require, and the scene then outlives nothing but the device.
  const std::size_t vertexCount = mesh.positions.size();
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertexCount));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), faceCount_));
  try {
    dev.check("rtcSetNewGeometryBuffer");
  } catch (...) {
    rtcReleaseGeometry(geometry);
    throw;
  }
  static_assert(sizeof(glm::vec3) == 3 * sizeof(float));
  if (vertexCount > 0)
    std::memcpy(vertices, mesh.positions.data(), vertexCount * sizeof(glm::vec3));
  for (std::size_t f = 0; f < faceCount_; ++f) {
    for (int k = 0; k < 3; ++k) indices[3 * f + k] = static_cast<unsigned>(topology.faces[f][k]);
  }
  rtcSetGeometryBuildQuality(geometry, buildQuality);
  rtcSetGeometryIntersectFilterFunction(geometry, collectHits);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(s.scene, geometry);
  rtcReleaseGeometry(geometry);
  dev.check("rtcCommitGeometry");
  rtcCommitScene(s.scene);
  dev.check("rtcCommitScene");

  bytes_ = static_cast<std::size_t>(std::max(0LL, dev.allocatedBytes.load() - bytesBefore));
  buildSeconds_ = watch.seconds();
}

EmbreeFaceScene::~EmbreeFaceScene() = default;

void EmbreeFaceScene::allHits(const FaceRay& ray, std::vector<FaceHit>& hits) const {
  hits.clear();
  HitContext context{};
  rtcInitIntersectContext(&context.base);
  context.sinks = &hits;
  RTCRayHit rayHit{};
  rayHit.ray.org_x = ray.origin.x;
  rayHit.ray.org_y = ray.origin.y;
  rayHit.ray.org_z = ray.origin.z;
  rayHit.ray.dir_x = ray.direction.x;
  rayHit.ray.dir_y = ray.direction.y;
  rayHit.ray.dir_z = ray.direction.z;
  rayHit.ray.tnear = ray.tNear;
  rayHit.ray.tfar = ray.tFar;
  rayHit.ray.mask = ~0u;
  rayHit.ray.id = 0;
  rayHit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayHit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  if (ray.tNear <= ray.tFar) rtcIntersect1(impl_->scene, &context.base, &rayHit);
  sortHits(hits, mayRepeatHits_);
}

namespace {

template <int K, class RayHitK>
void intersectPacket(RTCScene scene, std::span<const FaceRay> rays, HitContext& context) {
  alignas(64) int valid[K];
  alignas(64) RayHitK packet{};
  for (int i = 0; i < K; ++i) {
    const bool active = static_cast<std::size_t>(i) < rays.size();
    const FaceRay& r = rays[active ? i : 0];
    valid[i] = active && r.tNear <= r.tFar ? -1 : 0;
    packet.ray.org_x[i] = r.origin.x;
    packet.ray.org_y[i] = r.origin.y;
    packet.ray.org_z[i] = r.origin.z;
    packet.ray.dir_x[i] = r.direction.x;
    packet.ray.dir_y[i] = r.direction.y;
    packet.ray.dir_z[i] = r.direction.z;
    packet.ray.tnear[i] = r.tNear;
    packet.ray.tfar[i] = r.tFar;
    packet.ray.mask[i] = ~0u;
    packet.ray.id[i] = static_cast<unsigned>(i);
    packet.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    packet.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  if constexpr (K == 4) rtcIntersect4(valid, scene, &context.base, &packet);
  if constexpr (K == 8) rtcIntersect8(valid, scene, &context.base, &packet);
  if constexpr (K == 16) rtcIntersect16(valid, scene, &context.base, &packet);
}

}  // namespace

void EmbreeFaceScene::allHits(std::span<const FaceRay> rays,
                              std::span<std::vector<FaceHit>> hits) const {
  if (rays.size() != hits.size() || rays.size() > kMaxPacketRays) {
    throw UsageError("EmbreeFaceScene::allHits: packet of " + std::to_string(rays.size()) +
                     " rays with " + std::to_string(hits.size()) + " hit lists (at most " +
                     std::to_string(kMaxPacketRays) + ")");
  }
  for (auto& h : hits) h.clear();
  if (rays.empty()) return;
  HitContext context{};
  rtcInitIntersectContext(&context.base);
  context.base.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  context.sinks = hits.data();
  if (rays.size() <= 4) {
    intersectPacket<4, RTCRayHit4>(impl_->scene, rays, context);
  } else if (rays.size() <= 8) {
    intersectPacket<8, RTCRayHit8>(impl_->scene, rays, context);
  } else {
    intersectPacket<16, RTCRayHit16>(impl_->scene, rays, context);
  }
  for (auto& h : hits) sortHits(h, mayRepeatHits_);
}

namespace {

// The tree as Embree's builder leaves it: nodes in memory from rtcThreadLocalAlloc, owned by
// the RTCBVH, read once by flattenBvh.
struct BuildNode {
  bool leaf;
  unsigned count;
};

struct BuildInner {
  BuildNode head;
  BuildNode* children[8];
  RTCBounds bounds[8];
};

// A leaf is a BuildNode followed by its count face ids.
const int32_t* leafFaces(const BuildNode* leaf) {
  return reinterpret_cast<const int32_t*>(leaf + 1);
}

struct BuildContext {
  const TetMesh* mesh;
  const MeshTopology* topology;
};

void* createInner(RTCThreadLocalAllocator alloc, unsigned childCount, void*) {
  void* memory = rtcThreadLocalAlloc(alloc, sizeof(BuildInner), alignof(BuildInner));
  if (memory == nullptr) return nullptr;
  auto* node = new (memory) BuildInner{};
  node->head = {false, childCount};
  return node;
}

void setChildren(void* nodePtr, void** children, unsigned childCount, void*) {
  auto* node = static_cast<BuildInner*>(nodePtr);
  for (unsigned i = 0; i < childCount; ++i)
    node->children[i] = static_cast<BuildNode*>(children[i]);
}

void setBounds(void* nodePtr, const RTCBounds** bounds, unsigned childCount, void*) {
  auto* node = static_cast<BuildInner*>(nodePtr);
  for (unsigned i = 0; i < childCount; ++i) node->bounds[i] = *bounds[i];
}

void* createLeaf(RTCThreadLocalAllocator alloc, const RTCBuildPrimitive* prims, size_t count,
                 void*) {
  void* memory =
      rtcThreadLocalAlloc(alloc, sizeof(BuildNode) + count * sizeof(int32_t), alignof(BuildNode));
  if (memory == nullptr) return nullptr;
  auto* node = new (memory) BuildNode{true, static_cast<unsigned>(count)};
  auto* faces = reinterpret_cast<int32_t*>(node + 1);
  for (std::size_t i = 0; i < count; ++i) faces[i] = static_cast<int32_t>(prims[i].primID);
  return node;
}

// Spatial split of a face's reference: the bounds of the triangle's parts on either side of the
// plane, each cut to the reference's current bounds (which may already be a piece of it).
void splitFace(const RTCBuildPrimitive* prim, unsigned dim, float position, RTCBounds* left,
               RTCBounds* right, void* user) {
  const auto& context = *static_cast<const BuildContext*>(user);
  const TriFace& face = context.topology->faces[prim->primID];
  glm::vec3 leftLo(std::numeric_limits<float>::infinity()), leftHi(-leftLo);
  glm::vec3 rightLo = leftLo, rightHi = leftHi;
  const auto grow = [](glm::vec3& lo, glm::vec3& hi, const glm::vec3& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  };
  for (int k = 0; k < 3; ++k) {
    const glm::vec3& a = context.mesh->positions[face[k]];
    const glm::vec3& b = context.mesh->positions[face[(k + 1) % 3]];
    if (a[dim] <= position) grow(leftLo, leftHi, a);
    if (a[dim] >= position) grow(rightLo, rightHi, a);
    if ((a[dim] < position && position < b[dim]) || (b[dim] < position && position < a[dim])) {
      const float t = (position - a[dim]) / (b[dim] - a[dim]);
      glm::vec3 p = a + t * (b - a);
      p[dim] = position;
      grow(leftLo, leftHi, p);
      grow(rightLo, rightHi, p);
    }
  }
  const glm::vec3 lo(prim->lower_x, prim->lower_y, prim->lower_z);
  const glm::vec3 hi(prim->upper_x, prim->upper_y, prim->upper_z);
  // The interpolated crossing may be off by an ulp: the cut is kept at least as wide as the
  // plane's side of the reference, so no part of the face falls outside both halves.
  leftHi[dim] = std::max(leftHi[dim], position);
  rightLo[dim] = std::min(rightLo[dim], position);
  leftLo = glm::max(leftLo, lo);
  leftHi = glm::min(leftHi, hi);
  rightLo = glm::max(rightLo, lo);
  rightHi = glm::min(rightHi, hi);
  leftHi[dim] = std::min(leftHi[dim], position);
  rightLo[dim] = std::max(rightLo[dim], position);
  *left = RTCBounds{leftLo.x, leftLo.y, leftLo.z, 0.0f, leftHi.x, leftHi.y, leftHi.z, 0.0f};
  *right = RTCBounds{rightLo.x, rightLo.y, rightLo.z, 0.0f, rightHi.x, rightHi.y, rightHi.z, 0.0f};
}

void flattenBvh(const BuildNode* root, const glm::vec3& rootLo, const glm::vec3& rootHi,
                FaceBvh& out) {
  struct Pending {
    const BuildNode* node;
    int32_t slot;
    int depth;
  };
  out.nodes.push_back(FaceBvh::Node{rootLo, rootHi, 0, 0, true});
  std::vector<Pending> stack{{root, 0, 0}};
  while (!stack.empty()) {
    const Pending p = stack.back();
    stack.pop_back();
    out.depth = std::max(out.depth, p.depth);
    if (p.node->leaf) {
      FaceBvh::Node& node = out.nodes[p.slot];
      node.leaf = true;
      node.first = static_cast<int32_t>(out.faces.size());
      node.count = static_cast<uint16_t>(p.node->count);
      const int32_t* faces = leafFaces(p.node);
      out.faces.insert(out.faces.end(), faces, faces + p.node->count);
      ++out.leaves;
      continue;
    }
    const auto* inner = reinterpret_cast<const BuildInner*>(p.node);
    const auto first = static_cast<int32_t>(out.nodes.size());
    out.nodes[p.slot].leaf = false;
    out.nodes[p.slot].first = first;
    out.nodes[p.slot].count = static_cast<uint16_t>(inner->head.count);
    for (unsigned i = 0; i < inner->head.count; ++i) {
      const RTCBounds& b = inner->bounds[i];
      out.nodes.push_back(FaceBvh::Node{glm::vec3(b.lower_x, b.lower_y, b.lower_z),
                                        glm::vec3(b.upper_x, b.upper_y, b.upper_z), 0, 0, true});
    }
    for (unsigned i = 0; i < inner->head.count; ++i) {
      stack.push_back({inner->children[i], first + static_cast<int32_t>(i), p.depth + 1});
    }
  }
}

}  // namespace

FaceBvh buildFaceBvh(const EmbreeDevice& device, const TetMesh& mesh, const MeshTopology& topology,
                     const FaceBvhOptions& options) {
  if (options.maxLeafSize < 1 || options.maxLeafSize > RTC_BUILD_MAX_PRIMITIVES_PER_LEAF) {
    throw UsageError("face BVH: leaf size " + std::to_string(options.maxLeafSize) +
                     " is outside [1, " + std::to_string(RTC_BUILD_MAX_PRIMITIVES_PER_LEAF) + "]");
  }
  if (options.maxBranchingFactor < 2 || options.maxBranchingFactor > 8) {
    throw UsageError("face BVH: branching factor " + std::to_string(options.maxBranchingFactor) +
                     " is outside [2, 8]");
  }
  FaceBvh out;
  const std::size_t faceCount = topology.faces.size();
  if (faceCount == 0) return out;
  const bool spatialSplits = options.quality == BvhQuality::High;
  out.mayRepeatFaces = spatialSplits;

  // Spatial splits need room for the extra references they create.
  const std::size_t capacity = spatialSplits ? faceCount + faceCount / 16 : faceCount;
  std::vector<RTCBuildPrimitive> prims(capacity);
  const auto bounds = oneapi::tbb::parallel_reduce(
      oneapi::tbb::blocked_range<std::size_t>(0, faceCount, 4096),
      std::pair<glm::vec3, glm::vec3>(glm::vec3(std::numeric_limits<float>::infinity()),
                                      glm::vec3(-std::numeric_limits<float>::infinity())),
      [&](const oneapi::tbb::blocked_range<std::size_t>& r, std::pair<glm::vec3, glm::vec3> box) {
        for (std::size_t f = r.begin(); f < r.end(); ++f) {
          const TriFace& t = topology.faces[f];
          glm::vec3 lo = mesh.positions[t[0]], hi = lo;
          for (int k = 1; k < 3; ++k) {
            lo = glm::min(lo, mesh.positions[t[k]]);
            hi = glm::max(hi, mesh.positions[t[k]]);
          }
          prims[f] =
              RTCBuildPrimitive{lo.x, lo.y, lo.z, 0u, hi.x, hi.y, hi.z, static_cast<unsigned>(f)};
          box.first = glm::min(box.first, lo);
          box.second = glm::max(box.second, hi);
        }
        return box;
      },
      [](const std::pair<glm::vec3, glm::vec3>& a, const std::pair<glm::vec3, glm::vec3>& b) {
        return std::pair<glm::vec3, glm::vec3>(glm::min(a.first, b.first),
                                               glm::max(a.second, b.second));
      });

  EmbreeDevice::Impl& dev = *device.impl();
  const long long bytesBefore = dev.allocatedBytes.load();
  RTCBVH bvh = rtcNewBVH(dev.device);
  dev.check("rtcNewBVH");
  struct Release {
    RTCBVH bvh;
    ~Release() { rtcReleaseBVH(bvh); }
  } release{bvh};

  BuildContext context{&mesh, &topology};
  RTCBuildArguments args = rtcDefaultBuildArguments();
  args.byteSize = sizeof(args);
  args.buildQuality = toEmbree(options.quality);
  args.maxBranchingFactor = static_cast<unsigned>(options.maxBranchingFactor);
  args.maxLeafSize = static_cast<unsigned>(options.maxLeafSize);
  args.minLeafSize = static_cast<unsigned>(std::clamp(options.minLeafSize, 1, options.maxLeafSize));
  args.traversalCost = 1.0f;
  args.intersectionCost = options.faceCost;
  args.bvh = bvh;
  args.primitives = prims.data();
  args.primitiveCount = faceCount;
  args.primitiveArrayCapacity = capacity;
  args.createNode = createInner;
  args.setNodeChildren = setChildren;
  args.setNodeBounds = setBounds;
  args.createLeaf = createLeaf;
  args.splitPrimitive = spatialSplits ? splitFace : nullptr;
  args.userPtr = &context;
  const auto* root = static_cast<const BuildNode*>(rtcBuildBVH(&args));
  dev.check("rtcBuildBVH");
  if (root == nullptr) throw EmbreeError("embree: rtcBuildBVH: returned no tree");
  out.builderBytes =
      static_cast<std::size_t>(std::max(0LL, dev.allocatedBytes.load() - bytesBefore));
  flattenBvh(root, bounds.first, bounds.second, out);
  out.nodes.shrink_to_fit();
  out.faces.shrink_to_fit();
  return out;
}

}  // namespace vf
