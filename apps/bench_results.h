#pragma once
// Result files of `volflow bench`: one JSON record per run appended to results.jsonl (durably, so
// an interrupted run loses nothing), results.csv regenerated from it, and the machine description.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace vf::bench {

using Record = nlohmann::ordered_json;

// CPU model, cores, memory, compiler, build type, TBB version and the git commit of the
// repository that holds repoHint (empty when git or the repository is unavailable).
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
