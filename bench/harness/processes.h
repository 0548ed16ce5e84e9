#pragma once
// The harness's child processes: shell commands (machine description, peers, charts), the Python
// interpreter its scripts need, and the --isolate child that runs one point.
#include <string>
#include <vector>

namespace vf::bench {

// s in single quotes for /bin/sh.
std::string shellQuote(const std::string& s);

// stdout of a shell command without surrounding white space ("" when the command fails).
std::string commandOutput(const std::string& command);

// The first of python3 and /usr/bin/python3 for which `PYTHON probeArguments` exits with 0 (pyenv
// and virtualenv pythons often lack Debian's python3-matplotlib and python3-vtk9; the system one
// has them), or "" when neither does.
std::string findPython(const std::string& probeArguments);

// Runs this executable again with args (argv[0] first) and waits; a child running longer than
// timeoutSeconds (> 0) is killed. Returns "" when it exited with code 0, else what went wrong.
std::string runChild(const std::vector<std::string>& args, double timeoutSeconds);

// bench/plot.py on outDir; says on stderr why when the charts cannot be drawn.
void makeCharts(const std::string& outDir);

}  // namespace vf::bench
