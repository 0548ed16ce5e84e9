#include "engine/json_text.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "engine/error.h"

namespace vf {

void throwInvalidJson(std::string_view text, const std::string& sourceName, std::size_t byteOffset,
                      const std::string& why) {
  std::string detail = why;
  if (byteOffset == std::string_view::npos) {
    byteOffset = 0;
    const std::size_t open = detail.find('\'');
    const std::size_t close = detail.rfind('\'');
    if (open != std::string::npos && close > open + 1) {
      const std::size_t at = text.find(detail.substr(open + 1, close - open - 1));
      if (at != std::string_view::npos) byteOffset = at;
    }
  }
  // Drop nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 2: " prefix:
  // the line and column are given here, counted the same way.
  const std::size_t bracket = detail.find("] ");
  if (bracket != std::string::npos) detail = detail.substr(bracket + 2);
  const std::size_t colon = detail.find(": ", detail.find("parse error"));
  if (detail.rfind("parse error", 0) == 0 && colon != std::string::npos) {
    detail = detail.substr(colon + 2);
  }
  byteOffset = std::min(byteOffset, text.size());
  long long line = 1;
  std::size_t lineStart = 0;
  for (std::size_t i = 0; i < byteOffset; ++i) {
    if (text[i] == '\n') {
      ++line;
      lineStart = i + 1;
    }
  }
  const auto column = static_cast<long long>(byteOffset - lineStart) + 1;
  throwAtLine(sourceName, line, "column " + std::to_string(column) + ": invalid JSON: " + detail);
}

std::string readJsonFileText(const std::filesystem::path& path, const std::string& what) {
  if (std::filesystem::is_directory(path)) {
    throw DataError(path.string() + ": is a folder, not a " + what + " file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path.string() + ": cannot open the " + what + " file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw DataError(path.string() + ": cannot read the " + what + " file");
  return text.str();
}

}  // namespace vf
