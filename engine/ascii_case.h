#pragma once
// ASCII case folding (whatever the locale) for names compared case-insensitively: file extensions
// and suffixes that choose a reader or writer, and the keys and values of text headers.
#include <filesystem>
#include <string>
#include <string_view>

namespace vf {

// s with ASCII letters in lower case.
inline std::string asciiLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

// s with ASCII letters in upper case.
inline std::string asciiUpper(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  }
  return out;
}

// The path's extension (".vtu"), in lower case.
inline std::string lowerExtension(const std::filesystem::path& path) {
  return asciiLower(path.extension().string());
}

// The path's file name ("spxyz.bin"), in lower case.
inline std::string lowerFileName(const std::filesystem::path& path) {
  return asciiLower(path.filename().string());
}

}  // namespace vf
