#include "engine/error.h"

namespace vf {

void throwAtLine(const std::string& file, long long line, const std::string& message) {
  if (line > 0) throw DataError(file + ":" + std::to_string(line) + ": " + message);
  throw DataError(file + ": " + message);
}

void throwAtOffset(const std::string& file, long long byteOffset, const std::string& message) {
  throw DataError(file + ": byte offset " + std::to_string(byteOffset) + ": " + message);
}

void throwAtKey(const std::string& file, const std::string& key, const std::string& message) {
  throw DataError(file + ": key '" + key + "': " + message);
}

}  // namespace vf
