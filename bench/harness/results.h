#pragma once
// Result files of `volflow bench`: one JSON record per run appended to results.jsonl (durably, so
// an interrupted run loses nothing), results.csv regenerated from it, and the machine description.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/camera.h"

namespace vf::bench {

using Record = nlohmann::ordered_json;

// Version of the record layout; a reader of results.jsonl checks it.
constexpr int kRecordSchema = 1;

// The current time as ISO 8601 UTC ("2026-01-31T12:00:00Z").
std::string utcNow();

// Smallest, median, largest and mean of a list of samples (all 0 for an empty list).
struct Spread {
  double min = 0, median = 0, max = 0, mean = 0;
};
Spread spreadOf(std::vector<double> samples);
Record spreadRecord(const Spread& spread, bool withMean);

// A map's entries as an object (an empty map gives {}, not null).
template <class Map>
Record mapRecord(const Map& map) {
  Record r = Record::object();
  for (const auto& [k, v] : map) r[k] = v;
  return r;
}

// Position, focal point, view-up, angle, projection and near depth (the peer reads these keys).
Record cameraRecord(const Camera& camera);

// The 1-minute load average (-1 when unknown): timings are only comparable on an otherwise idle
// machine, and the load says how idle it was.
double loadAverage();

// CPU model, cores, memory, OS, compiler, build type, TBB version, the 1-minute load average, and
// the git commit of the repository that holds repoHint (empty when git or the repository is
// unavailable).
Record describeMachine(const std::filesystem::path& repoHint);

// Appends one record as one line with a single write and fsyncs it.
void appendRecord(const std::filesystem::path& jsonl, const Record& record);

// Every parsable line of the file in order (a torn last line from a crash is skipped with a
// warning). A missing file gives no records.
std::vector<Record> readRecords(const std::filesystem::path& jsonl,
                                std::vector<std::string>* warnings);

// The last record of each point, in the order points first appear.
std::vector<Record> latestPerPoint(const std::vector<Record>& records);

// Writes the records as CSV (atomically): fixed leading columns, then every other scalar field
// flattened with dotted names, numeric lists joined by ';'.
void writeRecordsCsv(const std::vector<Record>& records, const std::filesystem::path& csv);

}  // namespace vf::bench
