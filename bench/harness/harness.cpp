#include "bench/harness/harness.h"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bench/harness/config.h"
#include "bench/harness/point_run.h"
#include "bench/harness/processes.h"
#include "bench/harness/progress.h"
#include "bench/harness/reference_cache.h"
#include "bench/harness/results.h"
#include "bench/harness/scene_setup.h"
#include "engine/error.h"
#include "engine/threads.h"

namespace vf::bench {
namespace {

constexpr const char* kResultsFile = "results.jsonl";
constexpr const char* kCsvFile = "results.csv";
constexpr const char* kReferenceDir = "reference-cache";

}  // namespace

int runBench(const BenchOptions& o) {
  const int hardware = maxConcurrency();
  BenchConfig config = loadBenchConfig(o.config, hardware);
  for (auto& p : config.points) {
    if (o.repeats > 0) p.repeats = o.repeats;
    p.saveImages = p.saveImages || o.saveImages;
  }
  const auto jsonl = o.outDir / kResultsFile;
  const auto csv = o.outDir / kCsvFile;
  const Record machine = describeMachine(o.config.parent_path());
  ReferenceCache references(o.outDir / kReferenceDir);

  if (!o.workerPoint.empty()) {
    const auto it = std::find_if(config.points.begin(), config.points.end(),
                                 [&](const BenchPoint& p) { return p.id == o.workerPoint; });
    if (it == config.points.end()) throw UsageError("no point " + o.workerPoint + " in the config");
    const LoadedScene scene = loadScene(config.scenes[it->scene], it->scene);
    appendRecord(jsonl, runPoint(config, *it, scene, references, o.outDir, machine));
    return 0;
  }

  std::vector<std::string> warnings;
  std::vector<Record> existing = readRecords(jsonl, &warnings);
  if (!o.dryRun && !existing.empty() && !o.resume && !o.overwrite) {
    throw UsageError(jsonl.string() +
                     " already holds results: pass --resume to continue it, "
                     "--overwrite to start afresh, or choose another -o folder");
  }
  if (o.overwrite && !o.dryRun) {
    std::filesystem::remove(jsonl);
    std::filesystem::remove(csv);
    existing.clear();
    warnings.clear();
  }
  for (const auto& w : warnings) std::cerr << "bench: warning: " << w << "\n";

  std::map<std::string, std::string> statusOf;
  for (const Record& r : existing) statusOf[r.value("point", "")] = r.value("status", "");
  const auto finished = [&](const BenchPoint& p) {
    if (!o.resume) return false;
    const auto it = statusOf.find(p.id);
    if (it == statusOf.end()) return false;
    return !o.retryFailed || it->second == "ok";
  };

  std::vector<const BenchPoint*> pending;
  std::size_t filteredOut = 0;
  for (const auto& p : config.points) {
    if (!o.filter.empty() && describePoint(config, p).find(o.filter) == std::string::npos) {
      ++filteredOut;
      continue;
    }
    if (!finished(p)) pending.push_back(&p);
  }
  const std::size_t selected = config.points.size() - filteredOut;

  if (o.dryRun) {
    std::cout << "bench " << config.name << ": " << selected << " points, " << pending.size()
              << " to run, " << (selected - pending.size()) << " finished\n";
    std::size_t i = 0;
    for (const auto& p : config.points) {
      if (!o.filter.empty() && describePoint(config, p).find(o.filter) == std::string::npos)
        continue;
      const auto it = statusOf.find(p.id);
      const bool run = std::find(pending.begin(), pending.end(), &p) != pending.end();
      std::cout << ++i << "\t" << p.id << "\t" << p.experiment << "\t" << describePoint(config, p)
                << "\twarmup=" << p.warmup << " repeats=" << p.repeats
                << (p.accuracy ? " accuracy" : "")
                << (run ? ""
                        : "\t[" + (it == statusOf.end() ? std::string("done") : it->second) + "]")
                << "\n";
    }
    return 0;
  }

  std::filesystem::create_directories(o.outDir);
  std::ofstream(o.outDir / "machine.json") << machine.dump(2) << "\n";
  const auto configCopy = o.outDir / "config.json";
  std::error_code same;
  if (!std::filesystem::equivalent(o.config, configCopy, same)) {
    std::filesystem::copy_file(o.config, configCopy,
                               std::filesystem::copy_options::overwrite_existing);
  }

  std::cerr << "bench " << config.name << ": " << pending.size() << " of " << selected
            << " points to run -> " << o.outDir.string() << "\n";
  Progress progress(pending.size(), isatty(STDERR_FILENO) != 0);
  std::optional<LoadedScene> loaded;
  std::size_t failed = 0;
  for (std::size_t i = 0; i < pending.size(); ++i) {
    const BenchPoint& p = *pending[i];
    progress.begin(i, describePoint(config, p));
    Record record;
    if (o.isolate) {
      std::vector<std::string> args = {
          "volflow", "bench", o.config.string(), "-o", o.outDir.string(), "--worker", p.id};
      if (o.repeats > 0) {
        args.push_back("--repeats");
        args.push_back(std::to_string(o.repeats));
      }
      if (o.saveImages) args.push_back("--save-images");
      const std::size_t before = readRecords(jsonl, nullptr).size();
      const std::string problem = runChild(args, o.timeoutSeconds);
      const auto after = readRecords(jsonl, nullptr);
      if (problem.empty() && after.size() > before && after.back().value("point", "") == p.id) {
        record = after.back();
      } else {
        record = baseRecord(config, p, machine);
        record["error"] = problem.empty() ? "the child process recorded nothing" : problem;
        appendRecord(jsonl, record);
      }
    } else {
      if (!loaded || loaded->index != p.scene) {
        loaded.reset();  // free the previous scene before loading the next
        progress.begin(i, "loading " + config.scenes[p.scene].name);
        loaded = loadScene(config.scenes[p.scene], p.scene);
        progress.begin(i, describePoint(config, p));
      }
      record = runPoint(config, p, *loaded, references, o.outDir, machine);
      appendRecord(jsonl, record);
    }
    if (record.value("status", "") == "failed") ++failed;
    writeRecordsCsv(latestPerPoint(readRecords(jsonl, nullptr)), csv);
    progress.end(i + 1, summaryOf(record));
  }
  loaded.reset();
  if (pending.empty()) writeRecordsCsv(latestPerPoint(readRecords(jsonl, nullptr)), csv);

  std::cerr << "bench " << config.name << ": " << (pending.size() - failed) << " recorded, "
            << failed << " failed; results in " << jsonl.string() << " and " << csv.string()
            << "\n";
  if (o.charts) makeCharts(o.outDir.string());
  return o.failOnError && failed > 0 ? 1 : 0;
}

}  // namespace vf::bench
