#pragma once
// Turns a parsed scene into the data a renderer draws.
#include <cstddef>
#include <memory>

#include "engine/renderer.h"
#include "engine/scene.h"

namespace vf {

// Reads the mesh (building its topology) or the volume, picks the field, fills in the default
// transfer function over the data range when the scene has none, and the bounds. This is the one
// place a mesh's topology is built. `maxMemoryBytes` is the `max_memory` of the options the data
// will be rendered with (the scene file's merged with the command line's; 0: no limit): reading
// refuses data that would not fit before allocating it.
SceneData loadSceneData(const Scene& scene, std::size_t maxMemoryBytes);

// The same for a mesh already in memory: the scene's field, its transfer function or the
// default over the field's range, topology and bounds; `scene.sourceName` names it in errors.
SceneData meshSceneData(TetMesh mesh, const Scene& scene, std::size_t maxMemoryBytes);
// The same without copying a mesh or volume someone else holds (the Python module's objects).
SceneData meshSceneData(std::shared_ptr<const TetMesh> mesh, const Scene& scene,
                        std::size_t maxMemoryBytes);
SceneData volumeSceneData(std::shared_ptr<const Volume> volume, const Scene& scene,
                          std::size_t maxMemoryBytes);

// The same for a volume already in memory: the scene's field must be the volume's, its transfer
// function or the default over the voxel range, and the bounds.
SceneData volumeSceneData(Volume volume, const Scene& scene, std::size_t maxMemoryBytes);

// The same for a volume held in parts (distributed data mode): its geometry (no voxels) and the
// range [lo, hi] of its values that are not NaN (lo > hi: it has none) give the bounds and the
// transfer function volumeSceneData would; `volume` stays empty.
SceneData volumeSceneLayout(const Volume& geometry, double lo, double hi, const Scene& scene);

// The scene `volflow render` draws without a scene file: the SPX-style mesh, framed.
Scene builtInScene();
// The built-in scene's data without reading any file.
SceneData loadBuiltInData(const Scene& scene, std::size_t maxMemoryBytes);

// The scene's transfer function over a field's value range [lo, hi] of data within `bounds`: its
// own nodes or the default, with its recipe applied (as the loaders build it; a mesh split across
// ranks builds it from the whole mesh's range and bounds).
TransferFunction sceneTransferFunction(const Scene& scene, double lo, double hi,
                                       const Bounds3& bounds);

// The camera to render with: the scene's, or one that frames the data.
Camera sceneCamera(const Scene& scene, const SceneData& data);

}  // namespace vf
