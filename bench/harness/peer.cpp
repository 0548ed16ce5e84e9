#include "bench/harness/peer.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bench/harness/config.h"
#include "bench/harness/processes.h"
#include "datasets/mesh_io.h"
#include "engine/error.h"

namespace vf::bench {
namespace {

bool succeeds(const std::string& command) {
  return std::system(command.c_str()) == 0;
}

std::string tailOf(const std::filesystem::path& log, std::size_t chars) {
  std::ifstream in(log, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  if (text.size() > chars) text = "..." + text.substr(text.size() - chars);
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

nlohmann::json vec3(const glm::dvec3& v) {
  return {v.x, v.y, v.z};
}

// The mapper name vtk_peer.py takes for a peer name of the config.
std::string mapperOf(const std::string& peer) {
  return peer.substr(std::string("vtk-").size());
}

}  // namespace

PeerRun runPeer(const PeerRequest& request, const SceneData& data, const Camera& camera,
                const std::filesystem::path& workDir) {
  PeerRun run;
  const auto script = std::filesystem::path(VF_SOURCE_DIR) / "bench" / "peers" / "vtk_peer.py";
  if (!std::filesystem::exists(script)) {
    run.unavailable = "peer: " + script.string() + " not found";
    return run;
  }
  const std::string python = findPython(shellQuote(script.string()) + " probe");
  if (python.empty()) {
    run.unavailable = "peer: no python3 can import vtk (Debian: apt-get install python3-vtk9)";
    return run;
  }
  const bool isVolume = data.volume != nullptr;
  const std::string mapper = mapperOf(request.peer);
  if (isVolume != (mapper == "fixed-point")) {
    throw UsageError("peer " + request.peer + " renders " +
                     (mapper == "fixed-point" ? "volumes" : "tetrahedral meshes") +
                     ", not this scene");
  }
  // VTK's mappers need an OpenGL context even when their ray casting is on the CPU.
  std::string prefix;
  const char* display = std::getenv("DISPLAY");
  if (display == nullptr || *display == '\0') {
    if (!succeeds("command -v xvfb-run >/dev/null 2>&1")) {
      run.unavailable = "peer: no DISPLAY and no xvfb-run (Debian: apt-get install xvfb)";
      return run;
    }
    const int w = std::max(request.widthPx, 1280);
    const int h = std::max(request.heightPx, 1024);
    prefix = "xvfb-run -a -s " +
             shellQuote("-screen 0 " + std::to_string(w) + "x" + std::to_string(h) + "x24") + " ";
  }

  std::filesystem::create_directories(workDir);
  nlohmann::json in;
  in["mapper"] = mapper;
  if (isVolume) {
    const Volume& v = *data.volume;
    const auto raw = workDir / "volume.f32";
    std::ofstream out(raw, std::ios::binary);
    out.write(reinterpret_cast<const char*>(v.voxels.data()),
              static_cast<std::streamsize>(v.voxels.size() * sizeof(float)));
    if (!out) throw DataError(raw.string() + ": cannot write the peer's volume");
    in["data"] = {{"kind", "volume"},
                  {"raw", raw.string()},
                  {"dims", {v.dims.x, v.dims.y, v.dims.z}},
                  {"spacing", vec3(v.spacing)},
                  {"origin", vec3(v.origin)}};
  } else {
    if (!data.mesh || data.scalars == nullptr) throw UsageError("peer: the scene has no data");
    const auto vtu = workDir / "mesh.vtu";
    writeVtuMesh(*data.mesh, vtu);
    in["data"] = {{"kind", "mesh"}, {"vtu", vtu.string()}, {"field", data.scalars->name}};
  }
  const TransferFunction& tf = data.transferFunction;
  nlohmann::json color = nlohmann::json::array(), opacity = nlohmann::json::array();
  for (const auto& n : tf.colorNodes()) color.push_back({n.scalar, n.rgb.r, n.rgb.g, n.rgb.b});
  for (const auto& n : tf.opacityNodes()) opacity.push_back({n.scalar, n.opacity});
  in["transfer_function"] = {
      {"color", color}, {"opacity", opacity}, {"unit_distance", tf.unitDistance()}};
  in["camera"] = nlohmann::json::parse(cameraRecord(camera).dump());
  in["width"] = request.widthPx;
  in["height"] = request.heightPx;
  in["threads"] = request.threads;
  in["warmup"] = request.warmup;
  in["repeats"] = request.repeats;
  in["sample_distance"] = request.sampleDistance;
  in["integrator"] = request.integrator;
  const auto imagePath = workDir / "image.f32";
  in["image"] = imagePath.string();
  const auto inPath = workDir / "in.json", outPath = workDir / "out.json";
  const auto log = workDir / "peer.log";
  std::ofstream(inPath) << in.dump(1) << "\n";
  std::filesystem::remove(outPath);

  const std::string command = prefix + python + " " + shellQuote(script.string()) + " run " +
                              shellQuote(inPath.string()) + " " + shellQuote(outPath.string());
  if (!succeeds(command + " >" + shellQuote(log.string()) + " 2>&1") ||
      !std::filesystem::exists(outPath)) {
    throw DataError("peer " + request.peer + " failed: " + tailOf(log, 400));
  }
  nlohmann::json out;
  std::ifstream(outPath) >> out;
  run.frameSeconds = out.at("frame_seconds").get<std::vector<double>>();

  const std::size_t floats = static_cast<std::size_t>(request.widthPx) * request.heightPx * 4;
  std::error_code ec;
  if (std::filesystem::file_size(imagePath, ec) != floats * sizeof(float)) {
    throw DataError(imagePath.string() + ": the peer's image has the wrong size");
  }
  run.image = Image(request.widthPx, request.heightPx);
  std::ifstream pixels(imagePath, std::ios::binary);
  pixels.read(reinterpret_cast<char*>(run.image.pixels.data()),
              static_cast<std::streamsize>(floats * sizeof(float)));
  if (!pixels) throw DataError(imagePath.string() + ": cannot read the peer's image");

  run.info = Record::object();
  for (const char* key : {"vtk_version", "mapper_class", "integrator", "pixel_shift", "threads"}) {
    if (out.contains(key)) run.info[key] = out[key];
  }
  run.info["python"] = python;
  run.info["display"] = prefix.empty() ? "DISPLAY" : "xvfb-run";
  run.info["command"] = command;
  // The exported data can be large (a subdivided mesh); the small files stay for inspection.
  std::filesystem::remove(workDir / "volume.f32", ec);
  std::filesystem::remove(workDir / "mesh.vtu", ec);
  std::filesystem::remove(imagePath, ec);
  return run;
}

}  // namespace vf::bench
