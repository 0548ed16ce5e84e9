#pragma once
// The micro-benchmarks' meshes: the real SPX when ../shared is present (the paper's data set),
// else the built-in SPX-style mesh, turned into render data exactly as `volflow render` does.
#include <cstdio>
#include <filesystem>
#include <string>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/scene_loader.h"

namespace vf::bench {

// A file below ../shared/data/real, relative to the source tree.
inline std::filesystem::path realDataPath(const std::string& relative) {
  return std::filesystem::path(VF_SOURCE_DIR) / ".." / "shared" / "data" / "real" / relative;
}

inline TetMesh spxOrBuiltInMesh() {
  const std::filesystem::path real = realDataPath("spx/spx.off");
  if (std::filesystem::exists(real)) return readOffMesh(real);
  std::fprintf(stderr, "note: %s absent, using the built-in SPX-style mesh\n", real.c_str());
  return makeSpxStyleMesh();
}

// Topology, first field, bounds and the loader's default transfer function.
inline SceneData benchSceneData(TetMesh mesh) {
  Scene scene;
  scene.sourceName = "<bench>";
  return meshSceneData(std::move(mesh), scene);
}

}  // namespace vf::bench
