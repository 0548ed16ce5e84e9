#pragma once
// JSON text parsed into nlohmann's tree, with every way the parser can fail (syntax, numbers
// beyond double's range) reported as a DataError naming the file, line and column.
#include <filesystem>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace vf {

// "source:line: column C: invalid JSON: why"; byteOffset is 0-based, or npos when nlohmann gave
// none (then the offending token quoted in `why` is looked up in the text).
[[noreturn]] void throwInvalidJson(std::string_view text, const std::string& sourceName,
                                   std::size_t byteOffset, const std::string& why);

// The whole text of a JSON file on disk; `what` ("scene", "colour map") names it in the errors for
// a folder, a file that cannot be opened and a failed read.
std::string readJsonFileText(const std::filesystem::path& path, const std::string& what);

template <class JsonType = nlohmann::json>
JsonType parseJsonText(std::string_view text, const std::string& sourceName,
                       bool allowComments = false) {
  try {
    return JsonType::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/true,
                           allowComments);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann reports the 1-based byte position of the last character read.
    throwInvalidJson(text, sourceName, e.byte > 0 ? e.byte - 1 : 0, e.what());
  } catch (const nlohmann::json::out_of_range& e) {
    throwInvalidJson(text, sourceName, std::string_view::npos, e.what());
  }
}

}  // namespace vf
