#include "bench/harness/processes.h"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <thread>

#include "bench/harness/progress.h"
#include "engine/stats.h"

extern char** environ;

namespace vf::bench {
namespace {

std::string signalName(int sig) {
  const char* name = strsignal(sig);
  return std::to_string(sig) + (name ? std::string(" (") + name + ")" : "");
}

}  // namespace

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string commandOutput(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return "";
  std::string out;
  char buffer[512];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  if (pclose(pipe) != 0) return "";
  const auto begin = out.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  return out.substr(begin, out.find_last_not_of(" \t\r\n") - begin + 1);
}

std::string findPython(const std::string& probeArguments) {
  for (const char* candidate : {"python3", "/usr/bin/python3"}) {
    const std::string probe = std::string(candidate) + " " + probeArguments + " >/dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) return candidate;
  }
  return "";
}

std::string runChild(const std::vector<std::string>& args, double timeoutSeconds) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ) != 0) {
    return std::string("cannot start a child process: ") + std::strerror(errno);
  }
  const Stopwatch watch;
  int status = 0;
  bool timedOut = false;
  while (true) {
    const pid_t done = waitpid(pid, &status, timeoutSeconds > 0 ? WNOHANG : 0);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) return std::string("waitpid: ") + std::strerror(errno);
    if (timeoutSeconds > 0 && watch.seconds() > timeoutSeconds && !timedOut) {
      kill(pid, SIGKILL);
      timedOut = true;
    }
    if (timeoutSeconds > 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (timedOut) return "timed out after " + formatDuration(timeoutSeconds) + " (killed)";
  if (WIFSIGNALED(status)) return "crashed with signal " + signalName(WTERMSIG(status));
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
    return "the child exited with code " + std::to_string(WEXITSTATUS(status));
  }
  return "";
}

void makeCharts(const std::string& outDir) {
  const auto script = std::filesystem::path(VF_SOURCE_DIR) / "bench" / "plot.py";
  if (!std::filesystem::exists(script)) {
    std::cerr << "bench: charts skipped: " << script.string() << " not found\n";
    return;
  }
  const std::string python = findPython("-c 'import matplotlib'");
  if (python.empty()) {
    std::cerr << "bench: charts skipped: no python3 with matplotlib (Debian: apt-get install "
                 "python3-matplotlib); afterwards run: python3 "
              << script.string() << " " << outDir << "\n";
    return;
  }
  const std::string command = python + " " + shellQuote(script.string()) + " " + shellQuote(outDir);
  if (std::system(command.c_str()) != 0) {
    std::cerr << "bench: the chart script failed (results are intact): " << command << "\n";
  }
}

}  // namespace vf::bench
