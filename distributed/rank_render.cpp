#include "distributed/rank_render.h"

#include <memory>
#include <optional>

#include "datasets/scene_loader.h"
#include "datasets/volume_io.h"
#include "distributed/communicator.h"
#include "distributed/mpi_runtime.h"
#include "distributed/rank_renderers.h"
#include "engine/error.h"
#include "engine/flow_graph.h"
#include "engine/memory_budget.h"
#include "engine/renderer.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

namespace vf::dist {
namespace {

// Every rank compares its request's hash with rank 0's.
void checkAgreement(Communicator& comm, std::uint64_t hash) {
  ByteWriter w;
  w.put(hash);
  const std::vector<Bytes> all = allGather(comm, w.take());
  int differing = -1;
  ByteReader root(all[0]);
  const std::uint64_t rootHash = root.get<std::uint64_t>();
  for (int r = 1; r < comm.size() && differing < 0; ++r) {
    ByteReader reader(all[static_cast<std::size_t>(r)]);
    if (reader.get<std::uint64_t>() != rootHash) differing = r;
  }
  if (differing >= 0) {
    throw RankFailure("rank " + std::to_string(differing) + " of " + std::to_string(comm.size()) +
                          " runs a different scene or different options than rank 0 (every "
                          "rank must run the same command on the same scene file)",
                      comm.rank() == 0, true);
  }
}

Bytes rowBytes(const RankStatsRow& row) {
  ByteWriter w;
  w.put(row);
  return w.take();
}

}  // namespace

void checkDistributable(const Scene& scene, bool builtInScene, const RenderOptions& options) {
  if (options.distribute == DistributeMode::Off) return;
  if (options.bricks.blend == BlendSchedule::Tree) {
    throw UsageError(std::string("--distribute ") + toString(options.distribute) +
                     " composites in pipeline order; --blend tree does not apply");
  }
  if (options.distribute == DistributeMode::Data) {
    if (builtInScene || !scene.meshPath.empty()) {
      if (options.method != MethodKind::ZSweep) {
        throw UsageError(std::string("--distribute data renders tetrahedral meshes with --method "
                                     "zsweep, not ") +
                         toString(options.method));
      }
      return;
    }
    if (options.method != MethodKind::Bricks) {
      throw UsageError(std::string("--distribute data renders with --method bricks, not ") +
                       toString(options.method));
    }
  }
}

void renderOnRanks(const RankRequest& request,
                   const std::function<void(const RankResult&)>& writeOnRoot) {
  const std::unique_ptr<RankRuntime> runtime = startMpiRanks();
  Communicator& comm = runtime->world();
  const int me = comm.rank();
  const RenderOptions& options = request.options;
  try {
    checkAgreement(comm, fnv1a(request.agreement));
    const ThreadLimit threadLimit(options.threads);
    RankStatsRow row;
    RankResult result;
    result.ranks = comm.size();
    SceneData data;
    std::shared_ptr<const Renderer> renderer;
    std::unique_ptr<RankRenderer> share;
    const bool meshData = options.distribute == DistributeMode::Data &&
                          (request.builtInScene || !request.scene.meshPath.empty());
    TetMesh meshShare;

    std::optional<VolumeBoxReader> boxReader;
    const Stopwatch loadWatch;
    runPhase(comm, "load", [&] {
      checkDistributable(request.scene, request.builtInScene, options);
      if (meshData) {
        meshShare = loadMeshShare(comm, request.scene, request.builtInScene, options);
        return;
      }
      if (options.distribute == DistributeMode::Data) {
        checkOptionsRead(options, DataKind::Volume);  // makeRenderer checks in image mode
        // Every rank reads its box when the file allows it (the header only, here); else rank 0
        // reads the whole volume.
        boxReader = VolumeBoxReader::open(request.scene.volumePath);
        if (boxReader || me != 0) return;
      }
      data = request.builtInScene ? loadBuiltInData(request.scene, options.maxMemoryBytes)
                                  : loadSceneData(request.scene, options.maxMemoryBytes);
    });
    row.loadSeconds = loadWatch.seconds();
    result.setupStats.add("load", row.loadSeconds);

    const Stopwatch setupWatch;
    if (meshData) {
      // The split balances the cells' cost in the first frame.
      const auto firstView = [&](const Bounds3& bounds) {
        SceneData framing;
        framing.bounds = bounds;
        const Camera camera = sceneCamera(request.scene, framing);
        validateCamera(camera, request.scene.sourceName.c_str());
        return View(request.cameras(camera).front(), request.scene.widthPx, request.scene.heightPx);
      };
      MeshDataModeSetup setup = setUpMeshDataMode(comm, std::move(meshShare), request.scene,
                                                  options, firstView, result.setupStats);
      data = std::move(setup.shared);
      result.tets = setup.totalCells;
      row.cellsOwned = setup.cellsOwned;
      row.cellsHeld = setup.cellsHeld;
      row.redistributionBytesReceived = setup.bytesReceived;
      share = std::move(setup.renderer);
    } else if (options.distribute == DistributeMode::Data) {
      DataModeInput input;
      input.rootData = me == 0 && !boxReader ? &data : nullptr;
      input.boxReader = boxReader ? &*boxReader : nullptr;
      input.scene = &request.scene;
      DataModeSetup setup = setUpDataMode(comm, input, options, result.setupStats);
      result.voxels = setup.voxels;
      data = std::move(setup.shared);  // the whole volume is no longer needed
      row.rankVolumeBytes = setup.rankVolumeBytes;
      row.fileBytesRead = setup.fileBytesRead;
      share = std::move(setup.renderer);
    } else {
      runPhase(comm, "setup", [&] {
        renderer = makeRenderer(data, options, result.setupStats);
        checkMemoryBudget(
            renderFootprintBytes(data, *renderer, 1, request.scene.widthPx, request.scene.heightPx),
            options.maxMemoryBytes,
            "rank " + std::to_string(me) + ": render (data, setup and image)");
        share = makeImageModeRenderer(comm, renderer, data, options);
      });
      if (data.mesh) result.tets = static_cast<std::int64_t>(data.mesh->tets.size());
      if (data.volume) result.voxels = static_cast<std::int64_t>(data.volume->voxels.size());
    }
    row.setupSeconds = setupWatch.seconds();

    std::vector<Camera> cameras;
    runPhase(comm, "setup", [&] {
      const Camera camera = sceneCamera(request.scene, data);
      validateCamera(camera, request.scene.sourceName.c_str());
      cameras = request.cameras(camera);
    });

    for (std::size_t f = 0; f < cameras.size(); ++f) {
      const View view(cameras[f], request.scene.widthPx, request.scene.heightPx);
      RunStats stats;
      const Stopwatch frameWatch;
      runPhase(comm, "render (frame " + std::to_string(f) + ")", [&] {
        const Stopwatch watch;
        share->renderShare(view, stats);
        row.renderSeconds += watch.seconds();
      });
      Image image = share->assemble(comm, stats);
      row.compositeSeconds += stats.seconds["composite"];
      row.tiles += stats.counts["rank_tiles"];
      if (me == 0) {
        result.images.push_back(std::move(image));
        result.frameSeconds.push_back(frameWatch.seconds());
        result.frameStats.push_back(std::move(stats));
      }
    }
    row.waitSeconds = comm.traffic().waitSeconds;
    row.bytesSent = comm.traffic().bytesSent;
    row.messagesSent = comm.traffic().messagesSent;
    row.peakResidentBytes = static_cast<std::int64_t>(peakResidentBytes());
    const std::vector<Bytes> rows = gatherToRoot(comm, rowBytes(row));
    for (const Bytes& b : rows) {
      ByteReader reader(b);
      result.rankRows.push_back(reader.get<RankStatsRow>());
    }
    runPhase(comm, "write", [&] {
      if (me == 0) writeOnRoot(result);
    });
  } catch (const RankFailure& e) {
    // Every rank has the same failure. Rank 0 reports it before any rank ends: the launcher ends
    // the whole job as soon as one rank exits non-zero, which could cut rank 0 off before it
    // prints. The others wait for it here.
    if (e.reportHere() && request.reportFailure) request.reportFailure(e.what());
    allGather(comm, Bytes());
    throw RankFailure(e.what(), e.reportHere() && !request.reportFailure, e.usageError());
  } catch (const std::exception& e) {
    // Outside a checked phase (an exchange): the other ranks may wait on this one forever.
    runtime->abort(
        "rank " + std::to_string(me) + " of " + std::to_string(comm.size()) + ": " + e.what(), 1);
  }
}

}  // namespace vf::dist
