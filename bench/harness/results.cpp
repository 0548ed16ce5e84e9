#include "bench/harness/results.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>
#include <utility>

#include <oneapi/tbb/version.h>

#include "bench/harness/processes.h"
#include "engine/atomic_file.h"
#include "engine/error.h"

#ifndef VF_BUILD_TYPE
#define VF_BUILD_TYPE "unknown"
#endif

namespace vf::bench {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string compilerName() {
#if defined(__clang__)
  return std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  return std::string("gcc ") + __VERSION__;
#else
  return "unknown";
#endif
}

std::string sanitizerNames() {
  std::string names;
#if defined(__SANITIZE_ADDRESS__)
  names += "address ";
#endif
#if defined(__SANITIZE_THREAD__)
  names += "thread ";
#endif
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
  names += "address ";
#endif
#if __has_feature(thread_sanitizer)
  names += "thread ";
#endif
#endif
  return trim(names);
}

std::string dumpLine(const Record& record) {
  // Error messages may quote bytes of a bad file: replace invalid UTF-8 instead of throwing.
  return record.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

void flatten(const Record& value, const std::string& prefix,
             std::map<std::string, std::string>& out) {
  if (value.is_object()) {
    for (const auto& item : value.items()) {
      flatten(item.value(), prefix.empty() ? item.key() : prefix + "." + item.key(), out);
    }
    return;
  }
  if (value.is_array()) {
    std::string joined;
    for (const auto& v : value) {
      if (v.is_object() || v.is_array()) return;
      if (!joined.empty()) joined += ';';
      joined += v.is_string() ? v.get<std::string>() : dumpLine(v);
    }
    out[prefix] = joined;
    return;
  }
  if (value.is_null()) {
    out[prefix] = "";
  } else if (value.is_string()) {
    out[prefix] = value.get<std::string>();
  } else {
    out[prefix] = dumpLine(value);
  }
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char out[32];
  std::strftime(out, sizeof out, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return out;
}

Spread spreadOf(std::vector<double> v) {
  Spread s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  const std::size_t n = v.size();
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(n);
  return s;
}

Record spreadRecord(const Spread& s, bool withMean) {
  Record r;
  r["min"] = s.min;
  r["median"] = s.median;
  r["max"] = s.max;
  if (withMean) r["mean"] = s.mean;
  return r;
}

Record cameraRecord(const Camera& c) {
  Record r;
  r["position"] = {c.position.x, c.position.y, c.position.z};
  r["focal_point"] = {c.focalPoint.x, c.focalPoint.y, c.focalPoint.z};
  r["view_up"] = {c.viewUp.x, c.viewUp.y, c.viewUp.z};
  r["view_angle"] = c.viewAngleDeg;
  r["parallel_projection"] = c.parallelProjection;
  r["parallel_scale"] = c.parallelScale;
  r["near_depth"] = c.nearDepth;
  return r;
}

double loadAverage() {
  double load = -1.0;
  std::ifstream("/proc/loadavg") >> load;
  return load;
}

Record describeMachine(const std::filesystem::path& repoHint) {
  Record m;
  std::string cpu;
  std::set<std::pair<std::string, std::string>> physicalCores;
  {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    std::string physicalId;
    while (std::getline(in, line)) {
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      const std::string key = trim(line.substr(0, colon));
      const std::string value = trim(line.substr(colon + 1));
      if (cpu.empty() && (key == "model name" || key == "Hardware" || key == "cpu model")) {
        cpu = value;
      }
      if (key == "physical id") physicalId = value;
      if (key == "core id") physicalCores.emplace(physicalId, value);
    }
  }
  std::uint64_t memoryBytes = 0;
  {
    std::ifstream in("/proc/meminfo");
    std::string key;
    std::uint64_t kib = 0;
    while (in >> key >> kib) {
      if (key == "MemTotal:") {
        memoryBytes = kib * 1024;
        break;
      }
      in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    }
  }
  const unsigned logical = std::thread::hardware_concurrency();
  m["cpu"] = cpu.empty() ? "unknown" : cpu;
  m["logical_cores"] = logical;
  m["physical_cores"] = physicalCores.empty() ? logical : physicalCores.size();
  m["memory_bytes"] = memoryBytes;
  utsname u{};
  m["os"] = uname(&u) == 0 ? std::string(u.sysname) + " " + u.release + " " + u.machine : "unknown";
  m["compiler"] = compilerName();
  m["build_type"] = VF_BUILD_TYPE;
  m["sanitizers"] = sanitizerNames();
  m["tbb"] = std::to_string(TBB_VERSION_MAJOR) + "." + std::to_string(TBB_VERSION_MINOR);
  if (const double load = loadAverage(); load >= 0.0) m["load_average"] = load;
  const std::string dir = shellQuote(repoHint.empty() ? "." : repoHint.string());
  const std::string commit = commandOutput("git -C " + dir + " rev-parse HEAD 2>/dev/null");
  m["git_commit"] = commit;
  m["git_dirty"] =
      !commit.empty() &&
      !commandOutput("git -C " + dir + " status --porcelain --untracked-files=no 2>/dev/null")
           .empty();
  return m;
}

void appendRecord(const std::filesystem::path& jsonl, const Record& record) {
  std::string line = dumpLine(record) + "\n";
  const int fd = ::open(jsonl.c_str(), O_RDWR | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0)
    throw DataError(jsonl.string() + ": cannot open for appending: " + std::strerror(errno));
  // After a crash mid-line the file ends without a newline: start afresh so this record stays
  // whole and only the torn line is lost.
  struct stat st {};
  char last = '\n';
  if (::fstat(fd, &st) == 0 && st.st_size > 0 && ::pread(fd, &last, 1, st.st_size - 1) == 1 &&
      last != '\n') {
    line.insert(line.begin(), '\n');
  }
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw DataError(jsonl.string() + ": cannot append a result: " + why);
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const bool closed = ::close(fd) == 0;
  if (!synced || !closed) throw DataError(jsonl.string() + ": cannot sync a result to disk");
}

std::vector<Record> readRecords(const std::filesystem::path& jsonl,
                                std::vector<std::string>* warnings) {
  std::vector<Record> out;
  std::ifstream in(jsonl, std::ios::binary);
  if (!in) return out;
  std::string line;
  long long lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    if (trim(line).empty()) continue;
    try {
      Record r = Record::parse(line);
      if (r.is_object() && r.contains("point")) {
        out.push_back(std::move(r));
        continue;
      }
    } catch (const nlohmann::json::exception&) {
    }
    if (warnings != nullptr) {
      warnings->push_back(jsonl.string() + ":" + std::to_string(lineNo) +
                          ": not a result record (torn by an interrupted run?); skipped");
    }
  }
  return out;
}

std::vector<Record> latestPerPoint(const std::vector<Record>& records) {
  std::map<std::string, std::size_t> slot;
  std::vector<Record> out;
  for (const Record& r : records) {
    const std::string id = r.value("point", "");
    const auto it = slot.find(id);
    if (it == slot.end()) {
      slot.emplace(id, out.size());
      out.push_back(r);
    } else {
      out[it->second] = r;
    }
  }
  return out;
}

void writeRecordsCsv(const std::vector<Record>& records, const std::filesystem::path& csv) {
  static const char* const kLeading[] = {"point",
                                         "status",
                                         "config",
                                         "experiment",
                                         "scene",
                                         "params.method",
                                         "params.index",
                                         "params.integrator",
                                         "params.tiles",
                                         "threads",
                                         "width",
                                         "height",
                                         "frame_seconds.median",
                                         "frame_seconds.min",
                                         "frame_seconds.max",
                                         "setup_seconds",
                                         "accuracy.rmse",
                                         "accuracy.psnr_db",
                                         "accuracy.max_abs",
                                         "tets_per_second",
                                         "memory.peak_bytes",
                                         "load_imbalance.median",
                                         "error"};
  // Per-tile lists can hold thousands of entries; the JSON lines keep them.
  static const char* const kOmitted[] = {"work_item_seconds", "settings"};

  std::vector<std::map<std::string, std::string>> rows;
  std::set<std::string> columns;
  for (const Record& r : records) {
    Record copy = r;
    for (const char* k : kOmitted) copy.erase(k);
    std::map<std::string, std::string> row;
    flatten(copy, "", row);
    for (const auto& [k, v] : row) columns.insert(k);
    rows.push_back(std::move(row));
  }
  std::vector<std::string> order;
  for (const char* k : kLeading) {
    order.emplace_back(k);
    columns.erase(k);
  }
  order.insert(order.end(), columns.begin(), columns.end());

  AtomicFile file(csv);
  {
    std::ofstream out(file.temporaryPath(), std::ios::binary);
    for (std::size_t i = 0; i < order.size(); ++i) out << (i ? "," : "") << csvField(order[i]);
    out << "\n";
    for (const auto& row : rows) {
      for (std::size_t i = 0; i < order.size(); ++i) {
        const auto it = row.find(order[i]);
        out << (i ? "," : "") << (it == row.end() ? "" : csvField(it->second));
      }
      out << "\n";
    }
    if (!out.flush()) throw DataError(csv.string() + ": cannot write");
  }
  file.commit();
}

}  // namespace vf::bench
