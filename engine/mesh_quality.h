#pragma once
// Mesh diagnostics: degenerate, badly shaped, duplicated, non-manifold, non-conforming and
// overlapping cells of a tet mesh, found in O(n log n) from the mesh and its topology.
#include <cstddef>

#include "engine/mesh.h"

namespace vf {

// Thresholds of the diagnostics; the defaults are what `volflow info` reports.
struct MeshQualityOptions {
  // Zero-volume: |V| <= zeroVolumeRel * S^3, S the bounds' largest extent. 1e-12 is a thousandth
  // of the mean tet volume of a 10^9-tet mesh filling its bounds.
  double zeroVolumeRel = 1e-12;
  // Sliver: radius ratio 3 r_in / R_circ (1 for a regular tet, 0 for a flat one) below this.
  // Tets of cube splits score 0.72 (corner and Kuhn tets) to 1 (the 5-split's middle tet).
  double sliverRadiusRatio = 0.1;
  // About this many parallel rays (a square lattice along z over the bounds) estimate the volume
  // covered more than once.
  int overlapRays = 1 << 18;
};

// What analyzeMeshQuality found. Counts are of tets, vertices or faces as named.
struct MeshQuality {
  // Orientation by the sign of the volume; degenerate when |6 V| <= 1e-7 L^3 (L the tet's longest
  // edge): float positions carry ~1e-7 relative error, so flatter tets have no reliable sign.
  std::size_t positiveTets = 0;
  std::size_t negativeTets = 0;
  std::size_t degenerateTets = 0;
  double sumAbsVolume = 0.0;
  // Zero-volume tets (see MeshQualityOptions), including those with a repeated vertex index.
  std::size_t zeroVolumeTets = 0;
  std::size_t repeatedIndexTets = 0;
  // Tets (not zero-volume) with radius ratio below the threshold, and the smallest ratio (1 if
  // every tet is zero-volume).
  std::size_t sliverTets = 0;
  double minRadiusRatio = 1.0;
  // Vertices whose exact coordinates equal those of a lower-numbered vertex; vertices in no tet.
  std::size_t duplicatedVertices = 0;
  std::size_t unusedVertices = 0;
  // Faces of more than two tets (from MeshTopology).
  std::size_t nonManifoldFaces = 0;
  // Interior faces whose two tets lie on the same side of them: the tets overlap (a fold).
  std::size_t foldedFaces = 0;
  // Boundary faces lying inside the mesh: coplanar with, facing and overlapping (with positive
  // area) a boundary face of another tet, as at T-junctions or between duplicated vertices. The
  // area is that of the overlaps, each pair counted once.
  std::size_t nonConformingFaces = 0;
  double nonConformingArea = 0.0;
  // Volume covered by more than one tet (sum over the lattice rays of chord length covered twice
  // or more, times the ray spacing squared), the same lattice's estimate of sumAbsVolume (its
  // difference from sumAbsVolume shows the lattice's error), the ray spacing and the ray count.
  double overlapVolume = 0.0;
  // Overlaps up to this are float rounding where the two sides of a non-conforming interface
  // (coincident in exact arithmetic) cross: the coplanarity tolerance times the interface area,
  // plus 1e-9 of sumAbsVolume.
  double overlapTolerance = 0.0;
  double latticeVolume = 0.0;
  double latticeSpacing = 0.0;
  std::size_t latticeRays = 0;
};

// Analyses a mesh whose topology is buildTopology(mesh). Pure and deterministic (independent of
// the thread count); runs in parallel.
MeshQuality analyzeMeshQuality(const TetMesh& mesh, const MeshTopology& topology,
                               const MeshQualityOptions& options = {});

}  // namespace vf
