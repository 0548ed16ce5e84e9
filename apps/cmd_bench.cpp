#include <memory>

#include "apps/commands.h"
#include "bench/harness/harness.h"
#include "engine/error.h"

namespace vf::app {

void addBenchCommand(CLI::App& root) {
  auto* sub = root.add_subcommand(
      "bench",
      "Run a benchmark config: results.jsonl, results.csv and charts in the output folder");
  auto options = std::make_shared<bench::BenchOptions>();
  sub->add_option("config", options->config, "bench config (JSON), e.g. bench/configs/quick.json")
      ->required();
  sub->add_option("-o,--output", options->outDir, "output folder")->required();
  sub->add_flag("--dry-run", options->dryRun, "list the points and their state, run nothing");
  sub->add_flag("--resume", options->resume, "skip points that already have a result");
  sub->add_flag("--retry-failed", options->retryFailed,
                "with --resume, run failed and skipped points again");
  sub->add_flag("--overwrite", options->overwrite, "discard the folder's earlier results");
  sub->add_option("--repeats", options->repeats, "timed frames per point (overrides the config)")
      ->check(CLI::Range(1, 100000));
  sub->add_option("--filter", options->filter,
                  "run only points whose description (see --dry-run) contains this text");
  sub->add_flag("--isolate", options->isolate,
                "run each point in a child process: crashes and timeouts are recorded");
  sub->add_option("--timeout", options->timeoutSeconds, "with --isolate: seconds per point")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--save-images", options->saveImages,
                "keep every point's image as OUT/images/<point>.exr");
  sub->add_flag("--fail-on-error", options->failOnError, "exit with code 1 if a point failed");
  auto noChartsFlag = std::make_shared<bool>(false);
  sub->add_flag("--no-charts", *noChartsFlag, "do not call bench/plot.py at the end");
  sub->add_option("--worker", options->workerPoint)->group("");  // the --isolate child
  sub->callback([options, noChartsFlag] {
    if (options->retryFailed) options->resume = true;
    if (options->resume && options->overwrite) {
      throw UsageError("--resume and --overwrite contradict each other");
    }
    if (options->timeoutSeconds > 0 && !options->isolate) {
      throw UsageError("--timeout needs --isolate (a point is only stopped in a child process)");
    }
    options->charts = !*noChartsFlag;
    if (!options->workerPoint.empty()) options->resume = true;
    const int code = bench::runBench(*options);
    if (code != 0) throw DataError("bench: some points failed (--fail-on-error); see the results");
  });
}

}  // namespace vf::app
