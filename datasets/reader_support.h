#pragma once
// Private to datasets/: a cursor over a file's bytes in memory (FileBuffer, file_read.h) for the
// text readers (.off, legacy .vtk). The cursor tracks the line number so that errors can say
// "file:line: ..."; once a reader has jumped over binary bytes, lines stop being meaningful and
// errors name the byte offset instead.
#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include "datasets/file_read.h"
#include "datasets/volume_decode.h"
#include "engine/error.h"

namespace vf::detail {

class TextCursor {
 public:
  TextCursor(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  const std::string& file() const { return file_; }
  std::string_view text() const { return text_; }
  std::size_t offset() const { return pos_; }
  std::size_t remaining() const { return text_.size() - pos_; }
  long long line() const { return line_; }

  // '#' starts a comment running to the end of the line (for .off, not for .vtk data).
  void setHashComments(bool enabled) { hashComments_ = enabled; }

  // Moves to `offset` (after binary data the reader skipped itself); from then on errors name
  // byte offsets because the skipped bytes may hold any number of '\n'.
  void jumpTo(std::size_t offset) {
    pos_ = offset < text_.size() ? offset : text_.size();
    linesValid_ = false;
  }

  // "file:line: message" while lines are known, else "file: byte offset N: message".
  [[noreturn]] void fail(const std::string& message) const { failAt(pos_, message); }
  [[noreturn]] void failAt(std::size_t offset, const std::string& message) const {
    if (linesValid_) throwAtLine(file_, lineOfOffset(text_, offset), message);
    throwAtOffset(file_, static_cast<long long>(offset), message);
  }

  void skipWhitespace() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
      } else if (c == '#' && hashComments_) {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
        continue;
      } else if (!isBlank(c)) {
        return;
      }
      ++pos_;
    }
  }

  // Skips spaces and tabs but not line ends; true when the line ends here (or the text does).
  bool atLineEnd() {
    while (pos_ < text_.size() && isBlank(text_[pos_])) ++pos_;
    if (hashComments_ && pos_ < text_.size() && text_[pos_] == '#') {
      while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    }
    return pos_ == text_.size() || text_[pos_] == '\n';
  }

  // Consumes the rest of the current line including its '\n'; fails if it holds anything but
  // blanks (binary data in legacy .vtk starts right after the keyword line's '\n').
  void endLine(const char* what) {
    if (!atLineEnd()) fail("unexpected '" + std::string(peekToken()) + "' after " + what);
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
  }

  // The rest of the current line without its line end, consuming the '\n'.
  std::string_view restOfLine() {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    std::string_view result = text_.substr(start, pos_ - start);
    if (!result.empty() && result.back() == '\r') result.remove_suffix(1);
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
    return result;
  }

  bool atEnd() {
    skipWhitespace();
    return pos_ == text_.size();
  }

  // The next whitespace-separated token (empty at the end of the text).
  std::string_view token() {
    skipWhitespace();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !isSpace(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  std::string_view peekToken() {
    const std::size_t savedPos = pos_;
    const long long savedLine = line_;
    const std::string_view result = token();
    pos_ = savedPos;
    line_ = savedLine;
    return result;
  }

  // True (and consumed) if the next token equals `word`, ignoring ASCII case. Looks only at the
  // bytes of `word` and the one after it, so it is safe right before binary data.
  bool acceptWord(std::string_view word) {
    const std::size_t savedPos = pos_;
    const long long savedLine = line_;
    skipWhitespace();
    if (remaining() >= word.size() && equalsIgnoringCase(text_.substr(pos_, word.size()), word) &&
        (remaining() == word.size() || isSpace(text_[pos_ + word.size()]))) {
      pos_ += word.size();
      return true;
    }
    pos_ = savedPos;
    line_ = savedLine;
    return false;
  }

  // A finite or non-finite float; `what` names the value in the error message.
  float floatValue(const char* what) {
    const std::string_view t = token();
    float value = 0.0f;
    if (!parseFloat(t, value)) failToken(t, what);
    return value;
  }

  double doubleValue(const char* what) {
    const std::string_view t = token();
    double value = 0.0;
    if (!parseNumber(t, value)) failToken(t, what);
    return value;
  }

  long long integer(const char* what) {
    const std::string_view t = token();
    long long value = 0;
    if (!parseNumber(t, value)) failToken(t, what);
    return value;
  }

  [[noreturn]] void failToken(std::string_view t, const char* what) const {
    if (t.empty()) fail(std::string("unexpected end of file, expected ") + what);
    const std::size_t shown = t.size() < 40 ? t.size() : 40;
    failAt(pos_ - t.size(),
           std::string("expected ") + what + ", got '" + std::string(t.substr(0, shown)) + "'");
  }

  static bool isBlank(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
  }
  static bool isSpace(char c) { return c == '\n' || isBlank(c); }

  static bool equalsIgnoringCase(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (lower(a[i]) != lower(b[i])) return false;
    }
    return true;
  }

  // from_chars for the whole token, accepting a leading '+' as printf may write one.
  template <typename T>
  static bool parseNumber(std::string_view t, T& value) {
    const char* first = t.data();
    const char* last = t.data() + t.size();
    if (first != last && *first == '+') ++first;
    if (first == last) return false;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    return ec == std::errc() && ptr == last;
  }

  // Correctly rounded float; values beyond float range become +-inf and subnormals are kept (from
  // the double value) instead of being refused as out of range.
  static bool parseFloat(std::string_view t, float& value) {
    if (parseNumber(t, value)) return true;
    double wide = 0.0;
    if (!parseNumber(t, wide)) return false;
    constexpr double kMax = std::numeric_limits<float>::max();
    if (std::isfinite(wide) && std::fabs(wide) > kMax) {
      value = wide > 0 ? std::numeric_limits<float>::infinity()
                       : -std::numeric_limits<float>::infinity();
    } else {
      value = static_cast<float>(wide);
    }
    return true;
  }

 private:
  static char lower(char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; }

  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  long long line_ = 1;
  bool linesValid_ = true;
  bool hashComments_ = false;
};

// True for the integer sample types (ids, offsets and cell types must be stored as one).
inline bool isIntegerSample(SampleType type) {
  return type != SampleType::F32 && type != SampleType::F64;
}

namespace integer_decode {

template <typename In, typename Out>
Out saturate(In value) {
  if constexpr (std::is_signed_v<In>) {
    const long long wide = value;
    if (wide < static_cast<long long>(std::numeric_limits<Out>::min())) {
      return std::numeric_limits<Out>::min();
    }
    if (wide > static_cast<long long>(std::numeric_limits<Out>::max())) {
      return std::numeric_limits<Out>::max();
    }
    return static_cast<Out>(wide);
  } else {
    const unsigned long long wide = value;
    if (wide > static_cast<unsigned long long>(std::numeric_limits<Out>::max())) {
      return std::numeric_limits<Out>::max();
    }
    return static_cast<Out>(wide);
  }
}

template <typename In, typename Out>
void decode(const unsigned char* bytes, std::size_t count, bool swap, Out* out) {
  if constexpr (std::is_same_v<In, Out>) {
    if (!swap) {
      std::memcpy(out, bytes, count * sizeof(In));
      return;
    }
  }
  for (std::size_t i = 0; i < count; ++i) {
    unsigned char buffer[sizeof(In)];
    std::memcpy(buffer, bytes + i * sizeof(In), sizeof(In));
    if (swap) std::reverse(buffer, buffer + sizeof(In));
    In value;
    std::memcpy(&value, buffer, sizeof(In));
    out[i] = saturate<In, Out>(value);
  }
}

}  // namespace integer_decode

// Converts `count` integers of an integer `type` (no alignment needed, given byte order) to Out;
// values beyond Out's range saturate, so they still fail the caller's range checks.
template <typename Out>
void decodeIntegers(const unsigned char* bytes, std::size_t count, SampleType type, bool bigEndian,
                    Out* out) {
  using namespace integer_decode;
  if (count == 0) return;  // `bytes` and `out` may be null then
  const bool swap = bigEndian != (std::endian::native == std::endian::big);
  visitSampleType(type, [&](auto tag) {
    using Sample = typename decltype(tag)::type;
    if constexpr (std::is_integral_v<Sample>) decode<Sample>(bytes, count, swap, out);
  });
}

}  // namespace vf::detail
