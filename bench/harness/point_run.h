#pragma once
// One point of a config run in this process: the renderer built (setup timed apart), warm-up and
// timed frames, the record's timings, counts, memory, throughput and accuracy; or, for a point
// with a "peer" setting, the same fields from a VTK render (bench/harness/peer.h).
#include <filesystem>

#include "bench/harness/config.h"
#include "bench/harness/reference_cache.h"
#include "bench/harness/results.h"
#include "bench/harness/scene_setup.h"

namespace vf::bench {

// The fields every record has, with status "failed" until the run says otherwise.
Record baseRecord(const BenchConfig& config, const BenchPoint& point, const Record& machine);

// Runs the point on its loaded scene. Never throws: a failure is the record's status and error
// (a failing reference only sets accuracy_error). outDir receives images/ and peer-work/.
Record runPoint(const BenchConfig& config, const BenchPoint& point, const LoadedScene& scene,
                ReferenceCache& references, const std::filesystem::path& outDir,
                const Record& machine);

}  // namespace vf::bench
