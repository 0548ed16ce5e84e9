#pragma once
// Procedural datasets with known properties, deterministic for a given set of parameters.
#include "engine/mesh.h"
#include "engine/volume.h"

namespace vf {

// The built-in SPX-style mesh: non-convex with a slot and holes, irregular cells, about 2.9K
// vertices and 13K tets, a smooth scalar field in [0.2, 1].
TetMesh makeSpxStyleMesh();

// 1:8 subdivision, `levels` times: edge midpoints, the inner octahedron split along its shortest
// diagonal, midpoint scalars the mean of the endpoints. Conforming in, conforming out; the
// piecewise-linear field is unchanged.
TetMesh subdivideMesh(const TetMesh& mesh, int levels);

// An axis-aligned box [lo, hi] split into nx*ny*nz cubes, each cube into 5 or 6 tets (both
// orientations alternate), with scalar = a + b . position (constant when b is zero).
TetMesh makeBoxMesh(glm::dvec3 lo, glm::dvec3 hi, glm::ivec3 cells, int tetsPerCube,
                    double scalarOffset, glm::dvec3 scalarGradient);

// Volumes: Marschner-Lobb on n^3 in [-1, 1]^3; a linear ramp along x in [0, 1]; a constant box.
Volume makeMarschnerLobbVolume(int n);
Volume makeRampVolume(glm::ivec3 dims);
Volume makeConstantVolume(glm::ivec3 dims, float value);

}  // namespace vf
