// Loading SPX3 (the real SPX subdivided three times: 6,623,232 tets) from .vtu and building its
// faces and cell incidence (target <= 3 s on 2 cores, <= 100 bytes per tet).
//  - BM_LoadVtu: readVtuMesh alone;
//  - BM_BuildTopology: buildTopology on the loaded mesh;
//  - BM_LoadAndBuild: both, the figure the target is about;
//  - BM_FirstTouch: only getting fresh memory the size of mesh + topology from the kernel (on
//    virtual machines whose memory is populated lazily this floor is a large part of the rest).
// The argument is the thread count. Counters: bytes_per_tet = (mesh + topology) / tets, tets.
// The .vtu is written once to $TMPDIR/volflow-bench/spx3.vtu (from ../shared/data/real/spx/spx.off,
// or from the built-in SPX-style mesh when the real data is absent; the label says which).
// Run: build/<dir>/bench/load_bench --benchmark_repetitions=3
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/large_array.h"
#include "engine/mesh.h"
#include "engine/threads.h"

namespace vf {
namespace {

constexpr int kLevels = 3;

struct Source {
  std::filesystem::path vtu;
  std::string label;
};

// Writes the subdivided mesh once; later runs reuse the file.
Source spx3() {
  const auto dir = std::filesystem::temp_directory_path() / "volflow-bench";
  const auto real =
      std::filesystem::path(VF_SOURCE_DIR) / ".." / "shared" / "data" / "real" / "spx" / "spx.off";
  const bool haveReal = std::filesystem::exists(real);
  Source s{dir / (haveReal ? "spx3.vtu" : "spx-style3.vtu"),
           haveReal ? "SPX3 (real SPX x512)" : "SPX-style x512 (real SPX absent)"};
  if (!std::filesystem::exists(s.vtu)) {
    std::filesystem::create_directories(dir);
    const TetMesh base = haveReal ? readOffMesh(real) : makeSpxStyleMesh();
    writeVtuMesh(subdivideMesh(base, kLevels), s.vtu);
  }
  return s;
}

void setCounters(benchmark::State& state, const Source& s, const TetMesh& mesh,
                 const MeshTopology* topo) {
  const double bytes = static_cast<double>(mesh.bytes() + (topo ? topo->bytes() : 0));
  state.counters["tets"] = static_cast<double>(mesh.tetCount());
  state.counters["bytes_per_tet"] = bytes / static_cast<double>(mesh.tetCount());
  state.SetLabel(s.label);
}

void BM_LoadVtu(benchmark::State& state, const Source& s) {
  const ThreadLimit limit(static_cast<int>(state.range(0)));
  std::unique_ptr<TetMesh> mesh;
  for (auto _ : state) {
    mesh = std::make_unique<TetMesh>(readVtuMesh(s.vtu));
    benchmark::DoNotOptimize(mesh->tets.data());
    state.PauseTiming();
    mesh.reset();  // freeing is not part of loading
    state.ResumeTiming();
  }
  const TetMesh last = readVtuMesh(s.vtu);
  setCounters(state, s, last, nullptr);
}

void BM_BuildTopology(benchmark::State& state, const Source& s) {
  const TetMesh mesh = readVtuMesh(s.vtu);
  const ThreadLimit limit(static_cast<int>(state.range(0)));
  std::unique_ptr<MeshTopology> topo;
  for (auto _ : state) {
    topo = std::make_unique<MeshTopology>(buildTopology(mesh));
    benchmark::DoNotOptimize(topo->faces.data());
    state.PauseTiming();
    topo.reset();
    state.ResumeTiming();
  }
  const MeshTopology last = buildTopology(mesh);
  setCounters(state, s, mesh, &last);
}

void BM_LoadAndBuild(benchmark::State& state, const Source& s) {
  const ThreadLimit limit(static_cast<int>(state.range(0)));
  std::unique_ptr<TetMesh> mesh;
  std::unique_ptr<MeshTopology> topo;
  for (auto _ : state) {
    mesh = std::make_unique<TetMesh>(readVtuMesh(s.vtu));
    topo = std::make_unique<MeshTopology>(buildTopology(*mesh));
    benchmark::DoNotOptimize(topo->faces.data());
    state.PauseTiming();
    setCounters(state, s, *mesh, topo.get());
    topo.reset();
    mesh.reset();
    state.ResumeTiming();
  }
}

// The floor the machine sets: getting as many fresh bytes as SPX3's mesh and topology hold, from
// the kernel, faulted in (huge pages, all threads) and zeroed, with no other work.
void BM_FirstTouch(benchmark::State& state, const Source& s) {
  const TetMesh mesh = readVtuMesh(s.vtu);
  const MeshTopology topo = buildTopology(mesh);
  const std::size_t bytes = mesh.bytes() + topo.bytes();
  const ThreadLimit limit(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    std::vector<unsigned char> block;
    resizeLarge(block, bytes);
    benchmark::DoNotOptimize(block.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
  state.SetLabel(s.label);
}

}  // namespace
}  // namespace vf

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  const vf::Source source = vf::spx3();  // written once, outside the timed loops
  auto add = [&](const char* name, void (*fn)(benchmark::State&, const vf::Source&),
                 std::initializer_list<int64_t> threads) {
    auto* b = benchmark::RegisterBenchmark(name, fn, source);
    for (int64_t t : threads) b->Arg(t);
    b->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
  };
  add("BM_LoadVtu", vf::BM_LoadVtu, {1, 2});
  add("BM_BuildTopology", vf::BM_BuildTopology, {1, 2});
  add("BM_LoadAndBuild", vf::BM_LoadAndBuild, {2});
  add("BM_FirstTouch", vf::BM_FirstTouch, {2});
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
