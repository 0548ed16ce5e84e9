#include "bench/harness/progress.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>

namespace vf::bench {

std::string formatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long long s = std::llround(seconds);
  char out[32];
  if (s >= 3600) {
    std::snprintf(out, sizeof out, "%lldh%02lldm", s / 3600, (s / 60) % 60);
  } else if (s >= 60) {
    std::snprintf(out, sizeof out, "%lldm%02llds", s / 60, s % 60);
  } else {
    std::snprintf(out, sizeof out, "%llds", s);
  }
  return out;
}

std::string describePoint(const BenchConfig& config, const BenchPoint& p) {
  std::string out = config.scenes[p.scene].name + " " + std::to_string(p.widthPx) + "x" +
                    std::to_string(p.heightPx);
  for (const auto& [k, v] : p.settings) out += " " + k + "=" + v;
  return out;
}

std::string summaryOf(const Record& r) {
  const std::string status = r.value("status", "?");
  std::string out = status + "  " + r.value("scene", "") + " " +
                    std::to_string(r.value("width", 0)) + "x" +
                    std::to_string(r.value("height", 0));
  if (r.contains("params")) {
    out += " " + r["params"].value("method", "") + " t=" + std::to_string(r.value("threads", 0));
  }
  if (status == "ok") {
    char buf[96];
    std::snprintf(buf, sizeof buf, "  %.4g s (median of %d)",
                  r["frame_seconds"].value("median", 0.0), r.value("repeats", 0));
    out += buf;
    if (r.contains("accuracy")) {
      std::snprintf(buf, sizeof buf, "  rmse %.3g max %.3g", r["accuracy"].value("rmse", 0.0),
                    r["accuracy"].value("max_abs", 0.0));
      out += buf;
    }
  } else {
    out += "  " + r.value("error", "");
  }
  return out;
}

void Progress::begin(std::size_t done, const std::string& label) {
  if (!tty_) return;
  winsize ws{};
  const int columns =
      ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20 ? ws.ws_col : 100;
  constexpr int kBarWidth = 24;
  const double fraction = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  const int filled = static_cast<int>(fraction * kBarWidth);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kBarWidth, '.');
  const double elapsed = watch_.seconds();
  const std::string eta =
      done > 0
          ? formatDuration(elapsed / static_cast<double>(done) * static_cast<double>(total_ - done))
          : "?";
  std::string line = "[" + bar + "] " + std::to_string(done) + "/" + std::to_string(total_) +
                     " ETA " + eta + "  " + label;
  if (static_cast<int>(line.size()) >= columns) line.resize(static_cast<std::size_t>(columns - 1));
  std::cerr << "\r\033[K" << line << std::flush;
}

void Progress::end(std::size_t done, const std::string& summary) {
  if (tty_) std::cerr << "\r\033[K";
  std::cerr << "bench [" << done << "/" << total_ << "] " << summary << "\n" << std::flush;
}

}  // namespace vf::bench
