#include "apps/progress_line.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace vf::app {
namespace {

// Runs shorter than this show nothing; then the line is redrawn at this interval.
constexpr std::chrono::milliseconds kQuietFor{1500};
constexpr std::chrono::milliseconds kRedrawEvery{250};

std::string duration(double seconds) {
  char text[32];
  const long s = std::lround(seconds);
  if (s < 60) {
    std::snprintf(text, sizeof text, "%ld s", s);
  } else if (s < 3600) {
    std::snprintf(text, sizeof text, "%ld min %02ld s", s / 60, s % 60);
  } else {
    std::snprintf(text, sizeof text, "%ld h %02ld min", s / 3600, (s / 60) % 60);
  }
  return text;
}

}  // namespace

ProgressLine::ProgressLine(int frames) : frames_(frames) {
  if (isatty(STDERR_FILENO) == 1) thread_ = std::thread([this] { run(); });
}

ProgressLine::~ProgressLine() {
  finish();
}

void ProgressLine::finish() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (drawn_) {
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
    drawn_ = false;
  }
}

void ProgressLine::run() {
  const auto start = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_);
  if (wake_.wait_for(lock, kQuietFor, [this] { return stop_; })) return;
  do {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const int done = framesDone_.load(std::memory_order_relaxed);
    std::string line = "volflow: ";
    if (frames_ > 1) {
      line += "frame " + std::to_string(done) + "/" + std::to_string(frames_) + ", ";
    } else {
      line += "rendering, ";
    }
    line += duration(elapsed);
    if (done > 0 && done < frames_) {
      line += ", about " + duration(elapsed / done * (frames_ - done)) + " left";
    }
    std::fprintf(stderr, "\r\033[K%s", line.c_str());
    std::fflush(stderr);
    drawn_ = true;
  } while (!wake_.wait_for(lock, kRedrawEvery, [this] { return stop_; }));
}

}  // namespace vf::app
