#pragma once
// Peer renderers for `volflow bench` (bench/README.md "Peers"): VTK 9.1's volume mappers, driven
// through bench/peers/vtk_peer.py in a child process, on the scene data the harness loaded.
#include <filesystem>
#include <string>
#include <vector>

#include "bench/harness/results.h"
#include "engine/camera.h"
#include "engine/image.h"
#include "engine/renderer.h"

namespace vf::bench {

struct PeerRequest {
  std::string peer;        // one of peerNames()
  std::string integrator;  // one of peerIntegratorNames()
  int widthPx = 0;
  int heightPx = 0;
  int threads = 1;
  int warmup = 1;
  int repeats = 1;
  double sampleDistance = 1.0;  // world units between samples (fixed-point mapper)
};

struct PeerRun {
  std::string unavailable;  // non-empty: the peer cannot run on this machine, and why
  std::vector<double> frameSeconds;
  Image image;  // premultiplied RGBA, row 0 at the top
  Record info;  // VTK version, mapper class, integrator, pixel shift, command
};

// Exports the scene's data into workDir (mesh as .vtu, volume as raw float32), renders it with the
// peer, and reads back the timings and the image. Throws DataError when the peer fails (with the
// end of its log); returns `unavailable` when python3-vtk9, or a display or xvfb-run, is missing.
PeerRun runPeer(const PeerRequest& request, const SceneData& data, const Camera& camera,
                const std::filesystem::path& workDir);

}  // namespace vf::bench
