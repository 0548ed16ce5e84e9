#pragma once
// `volflow render --distribute image|data` under an MPI launcher: every rank runs the same
// command; rank 0 alone writes the images and the stats.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/image.h"
#include "engine/render_options.h"
#include "engine/scene.h"
#include "engine/stats.h"

namespace vf::dist {

// What each rank did, for rank 0's --stats.
struct RankStatsRow {
  double loadSeconds = 0.0;
  double setupSeconds = 0.0;
  double renderSeconds = 0.0;     // its share of the frames
  double compositeSeconds = 0.0;  // assembling the frames (includes waiting)
  double waitSeconds = 0.0;       // blocked receiving
  std::int64_t bytesSent = 0;
  std::int64_t messagesSent = 0;
  std::int64_t peakResidentBytes = 0;
  std::int64_t rankVolumeBytes = 0;  // data mode: the voxels of its box (with the halo)
  std::int64_t fileBytesRead = 0;    // data mode, a file read in parts: bytes it read from it
  std::int64_t tiles = 0;            // image mode: tiles rendered, summed over the frames
  // Mesh data mode: the cells whose centroid lies in its box, the cells it holds (with the
  // duplicated ones that cross into the box), and the bytes of cells other ranks sent it.
  std::int64_t cellsOwned = 0;
  std::int64_t cellsHeld = 0;
  std::int64_t redistributionBytesReceived = 0;
};

struct RankRequest {
  Scene scene;
  bool builtInScene = false;
  RenderOptions options;  // options.distribute is Image or Data
  // Everything every rank must agree on (scene text, options, size, frames), compared by hash.
  std::string agreement;
  // The frames' cameras from the scene's camera.
  std::function<std::vector<Camera>(const Camera&)> cameras;
  // Prints a failure of the ranks (on rank 0, while every rank still runs); when set, the
  // RankFailure that renderOnRanks throws afterwards is not to be reported again.
  std::function<void(const std::string&)> reportFailure;
};

// On rank 0 after every frame has been assembled.
struct RankResult {
  int ranks = 1;
  std::vector<Image> images;
  std::vector<RunStats> frameStats;    // rank 0's
  std::vector<double> frameSeconds;    // wall seconds per frame (render and assembly)
  RunStats setupStats;                 // rank 0's
  std::vector<RankStatsRow> rankRows;  // per rank
  std::int64_t tets = 0, voxels = 0;
};

// Starts the MPI ranks, checks that every rank runs the same request, loads, sets up, renders and
// assembles the frames, then calls writeOnRoot on rank 0. A failure of any rank in any phase ends
// every rank with RankFailure naming the first failed rank and its cause (printed by rank 0
// only); one that leaves the ranks unable to agree ends the job through MPI_Abort.
void renderOnRanks(const RankRequest& request,
                   const std::function<void(const RankResult&)>& writeOnRoot);

// The request's refusals that do not need ranks (also checked without a launcher, so that the
// single-node run refuses what the distributed one would): data mode renders volumes with method
// bricks and meshes with method zsweep; neither mode takes the tree blend.
void checkDistributable(const Scene& scene, bool builtInScene, const RenderOptions& options);

}  // namespace vf::dist
