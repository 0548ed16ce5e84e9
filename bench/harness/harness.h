#pragma once
// `volflow bench`: runs the points of a config (bench/harness/config.h), one JSON record per run
// (bench/harness/results.h), with reference images cached per scene, camera and size, then charts.
// bench/harness/README.md maps the folder.
#include <filesystem>
#include <string>

namespace vf::bench {

struct BenchOptions {
  std::filesystem::path config;
  std::filesystem::path outDir;
  bool dryRun = false;        // list the points, run nothing, write nothing
  bool resume = false;        // skip points that already have a record in outDir
  bool retryFailed = false;   // with resume: run failed and skipped points again
  bool overwrite = false;     // start outDir's results afresh
  bool charts = true;         // call bench/plot.py at the end
  bool isolate = false;       // each point in a child process (crashes and timeouts recorded)
  bool failOnError = false;   // exit code 1 when a point failed
  bool saveImages = false;    // keep every point's image in outDir/images (as "save_images")
  int repeats = 0;            // > 0 overrides the config's repeats
  double timeoutSeconds = 0;  // isolate: a point running longer is killed and recorded
  std::string filter;         // run only points whose description contains this text
  std::string workerPoint;    // internal: run just this point id (the isolate child)
};

// Runs the benchmark and returns the process exit code. Throws UsageError / DataError for a bad
// command line or config; a failing point is recorded, not thrown.
int runBench(const BenchOptions& options);

}  // namespace vf::bench
