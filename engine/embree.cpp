#include "engine/embree.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <mutex>
#include <thread>
#include <unordered_map>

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

}  // namespace vf
