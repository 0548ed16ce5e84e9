#pragma once
// Errors thrown by volflow. The `volflow` command is the one place that catches them.
#include <stdexcept>
#include <string>

namespace vf {

// Bad input data or scene content: exit code 1. The message names the file and the line, byte
// offset or key that is wrong.
class DataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A command line that cannot be honoured: exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A run stopped on request (engine/cancellation.h) before it finished.
class Cancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "file:line: message" (line 0 means the whole file).
[[noreturn]] void throwAtLine(const std::string& file, long long line, const std::string& message);
// "file: byte offset N: message".
[[noreturn]] void throwAtOffset(const std::string& file, long long byteOffset,
                                const std::string& message);
// "file: key 'a.b.c': message" for scene and config files.
[[noreturn]] void throwAtKey(const std::string& file, const std::string& key,
                             const std::string& message);

}  // namespace vf
