#include "bench/harness/reference_cache.h"

#include <exception>
#include <fstream>
#include <new>

#include <nlohmann/json.hpp>

#include "engine/image_io.h"
#include "engine/renderer.h"
#include "engine/stats.h"
#include "passes/render_methods.h"

namespace vf::bench {
namespace {

// The data file's identity: a changed file gets a new reference.
std::string fileStamp(const std::filesystem::path& p) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(p, ec);
  if (ec) return p.string() + " (absent)";
  const auto mtime = std::filesystem::last_write_time(p, ec).time_since_epoch().count();
  return p.string() + " " + std::to_string(size) + " " + std::to_string(mtime);
}

std::string sizeText(int widthPx, int heightPx) {
  return std::to_string(widthPx) + "x" + std::to_string(heightPx);
}

std::string keyFor(const SceneSpec& spec, const Camera& camera, int widthPx, int heightPx) {
  nlohmann::json key;
  key["scene"] = spec.definition;
  if (!spec.path.empty()) key["file"] = fileStamp(spec.path);
  key["camera"] = nlohmann::json::parse(cameraRecord(camera).dump());
  key["size"] = sizeText(widthPx, heightPx);
  return stableHash(key.dump());
}

}  // namespace

ReferenceResult ReferenceCache::get(const SceneSpec& spec, const LoadedScene& scene, int widthPx,
                                    int heightPx) {
  ReferenceResult r;
  r.key = keyFor(spec, scene.camera, widthPx, heightPx);
  if (const auto it = failures_.find(r.key); it != failures_.end()) {
    r.error = it->second;
    return r;
  }
  const auto path = dir_ / (r.key + ".exr");
  try {
    if (std::filesystem::exists(path)) {
      r.image = readImage(path);
      r.cached = true;
      return r;
    }
    RenderOptions options = scene.scene.render;
    options.method = MethodKind::Reference;
    options.integrator.kind = IntegratorKind::Exact;
    options.threads = 0;
    RunStats stats;
    const Stopwatch watch;
    const auto renderer = makeRenderer(scene.data, options, stats);
    r.image = renderer->renderFrame(View(scene.camera, widthPx, heightPx), stats);
    r.seconds = watch.seconds();
    std::filesystem::create_directories(dir_);
    writeImage(*r.image, path);
    Record meta;
    meta["scene"] = spec.definition;
    meta["size"] = sizeText(widthPx, heightPx);
    meta["camera"] = cameraRecord(scene.camera);
    meta["seconds"] = r.seconds;
    meta["created"] = utcNow();
    std::ofstream(dir_ / (r.key + ".json")) << meta.dump(2) << "\n";
  } catch (const std::bad_alloc&) {
    r.image.reset();
    r.error = "reference: out of memory";
  } catch (const std::exception& e) {
    r.image.reset();
    r.error = std::string("reference: ") + e.what();
  }
  if (!r.error.empty()) failures_[r.key] = r.error;
  return r;
}

}  // namespace vf::bench
