// The DataArray codec of VTK XML files (vtk_xml_codec.h): base64 decoded on demand, the binary
// payload's header (plain or zlib block table), ascii values.
#include "datasets/vtk_xml_codec.h"

#include <algorithm>
#include <bit>
#include <optional>

namespace vf::detail {

std::optional<SampleType> sampleTypeOf(std::string_view name) {
  if (name == "Int8" || name == "Char") return SampleType::I8;
  if (name == "UInt8" || name == "UChar") return SampleType::U8;
  if (name == "Int16") return SampleType::I16;
  if (name == "UInt16") return SampleType::U16;
  if (name == "Int32") return SampleType::I32;
  if (name == "UInt32") return SampleType::U32;
  if (name == "Int64") return SampleType::I64;
  if (name == "UInt64") return SampleType::U64;
  if (name == "Float32") return SampleType::F32;
  if (name == "Float64") return SampleType::F64;
  return std::nullopt;
}

namespace {

// Base64 decoded on demand, group by group; a group may carry '=' padding anywhere, because VTK
// encodes the header of a compressed array apart from its blocks. Positions are indices into
// `text`; errors add `errorBase` to name the byte offset in the file.
class Base64Stream {
 public:
  Base64Stream(const VtkXmlFile& file, std::string_view text, std::size_t begin,
               std::size_t errorBase)
      : file_(file), text_(text), pos_(begin), errorBase_(errorBase) {}

  std::size_t position() const { return errorBase_ + pos_; }
  // An upper bound on the bytes still to come (a header claiming more is refused).
  std::size_t remainingBound() const {
    return (text_.size() - pos_) / 4 * 3 + 3 + (pendingSize_ - pendingPos_);
  }

  // Reads exactly n bytes; fails naming `what` when the text ends first.
  void read(unsigned char* out, std::size_t n, const std::string& what) {
    for (std::size_t i = 0; i < n; ++i) {
      if (pendingPos_ == pendingSize_ && !decodeGroup()) {
        file_.failAt(position(), what + ": base64 data ends after " + std::to_string(i) + " of " +
                                     std::to_string(n) + " bytes");
      }
      out[i] = pending_[pendingPos_++];
    }
  }

 private:
  static int valueOf(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  }

  bool decodeGroup() {
    while (true) {
      unsigned values[4] = {0, 0, 0, 0};
      int count = 0;
      int padding = 0;
      std::size_t groupStart = pos_;
      while (count < 4 && pos_ < text_.size()) {
        const char c = text_[pos_];
        if (TextCursor::isSpace(c)) {
          ++pos_;
          continue;
        }
        if (count == 0) groupStart = pos_;
        if (c == '=') {
          if (count < 2) file_.failAt(errorBase_ + pos_, "bad base64 data: misplaced '='");
          ++padding;
        } else {
          const int v = valueOf(c);
          if (v < 0 || padding > 0) {
            const bool printable = c >= 32 && c < 127;
            file_.failAt(errorBase_ + pos_, std::string("bad base64 character '") +
                                                (printable ? std::string(1, c) : "?") + "'");
          }
          values[count] = static_cast<unsigned>(v);
        }
        ++count;
        ++pos_;
      }
      if (count == 0) return false;
      if (count == 1) {
        file_.failAt(errorBase_ + groupStart, "bad base64 data: a lone character ends the data");
      }
      // Missing padding at the very end is tolerated: 2 or 3 characters still carry 1 or 2 bytes.
      const unsigned triple = (values[0] << 18) | (values[1] << 12) | (values[2] << 6) | values[3];
      pending_[0] = static_cast<unsigned char>(triple >> 16);
      pending_[1] = static_cast<unsigned char>(triple >> 8);
      pending_[2] = static_cast<unsigned char>(triple);
      pendingSize_ = static_cast<std::size_t>((count - padding) * 6 / 8);
      pendingPos_ = 0;
      if (pendingSize_ > 0) return true;
    }
  }

  const VtkXmlFile& file_;
  std::string_view text_;
  std::size_t pos_;
  std::size_t errorBase_;
  unsigned char pending_[3] = {0, 0, 0};
  std::size_t pendingSize_ = 0;
  std::size_t pendingPos_ = 0;
};

// The encoded bytes of one array: raw appended bytes of the file, or a base64 stream.
class ByteSource {
 public:
  // Raw bytes [begin, end) of the file.
  ByteSource(const VtkXmlFile& file, std::size_t begin, std::size_t end)
      : file_(file), begin_(begin), pos_(begin), end_(end) {}
  // Base64 text from `begin`; errors add `errorBase` to positions in `text`.
  ByteSource(const VtkXmlFile& file, std::string_view text, std::size_t begin,
             std::size_t errorBase)
      : file_(file), begin_(errorBase + begin), pos_(0), end_(0) {
    stream_.emplace(file, text, begin, errorBase);
  }

  std::size_t begin() const { return begin_; }
  std::size_t position() const { return stream_ ? stream_->position() : pos_; }
  std::size_t remainingBound() const { return stream_ ? stream_->remainingBound() : end_ - pos_; }

  void read(unsigned char* out, std::size_t n, const std::string& what) {
    if (stream_) return stream_->read(out, n, what);
    std::memcpy(out, view(n, what), n);
  }

  // n bytes in place (raw) or decoded into `scratch` (base64).
  const unsigned char* view(std::size_t n, std::vector<unsigned char>& scratch,
                            const std::string& what) {
    if (!stream_) return view(n, what);
    scratch.resize(n);
    stream_->read(scratch.data(), n, what);
    return scratch.data();
  }

 private:
  const unsigned char* view(std::size_t n, const std::string& what) {
    if (n > end_ - pos_) {
      file_.failAt(pos_, what + ": the data ends after " + std::to_string(end_ - pos_) + " of " +
                             std::to_string(n) + " bytes");
    }
    const unsigned char* result = file_.buffer.bytes() + pos_;
    pos_ += n;
    return result;
  }

  const VtkXmlFile& file_;
  std::size_t begin_;
  std::size_t pos_;
  std::size_t end_;
  std::optional<Base64Stream> stream_;
};

std::uint64_t readHeaderWord(ByteSource& source, const VtkXmlFile& file, const std::string& what) {
  unsigned char word[8];
  const std::size_t size = file.headerUInt64 ? 8 : 4;
  source.read(word, size, what);
  if (file.bigEndian == (std::endian::native == std::endian::little))
    std::reverse(word, word + size);
  if (size == 8) {
    std::uint64_t value;
    std::memcpy(&value, word, 8);
    return value;
  }
  std::uint32_t value;
  std::memcpy(&value, word, 4);
  return value;
}

void decodeBinaryPayload(const VtkXmlFile& file, ByteSource& source, DecodedArray& array) {
  const std::string what = describe(array);
  const std::size_t headerBytes = file.headerUInt64 ? 8 : 4;
  if (!file.zlib) {
    const std::uint64_t size = readHeaderWord(source, file, what);
    if (size > source.remainingBound()) {
      file.failAt(source.begin(), what + ": the header claims " + std::to_string(size) +
                                      " bytes but only " + std::to_string(source.remainingBound()) +
                                      " remain");
    }
    array.data = source.view(static_cast<std::size_t>(size), array.owned, what);
    array.size = static_cast<std::size_t>(size);
    return;
  }
  const std::uint64_t blocks = readHeaderWord(source, file, what);
  const std::uint64_t blockSize = readHeaderWord(source, file, what);
  const std::uint64_t lastSize = readHeaderWord(source, file, what);
  if (blocks > source.remainingBound() / headerBytes) {
    file.failAt(source.begin(), what + ": the compression header claims " + std::to_string(blocks) +
                                    " blocks, more than the file can hold");
  }
  std::vector<std::uint64_t> compressed(static_cast<std::size_t>(blocks));
  std::uint64_t compressedTotal = 0;
  for (auto& size : compressed) {
    size = readHeaderWord(source, file, what);
    compressedTotal += size;
    if (size > source.remainingBound() || compressedTotal > source.remainingBound()) {
      file.failAt(source.begin(), what +
                                      ": the compression header claims more compressed bytes "
                                      "than the " +
                                      std::to_string(source.remainingBound()) + " that remain");
    }
  }
  if (blocks > 0 && (blockSize == 0 || lastSize > blockSize)) {
    file.failAt(source.begin(), what + ": bad compression header (block size " +
                                    std::to_string(blockSize) + ", last block " +
                                    std::to_string(lastSize) + ")");
  }
  std::vector<unsigned char> scratch;
  for (std::size_t b = 0; b < compressed.size(); ++b) {
    const std::uint64_t expected =
        (b + 1 == compressed.size() && lastSize != 0) ? lastSize : blockSize;
    const std::size_t at = source.position();
    const auto size = static_cast<std::size_t>(compressed[b]);
    const unsigned char* data = source.view(size, scratch, what);
    const std::vector<unsigned char> block =
        inflateExactly(data, size, static_cast<std::size_t>(expected), DeflateWrapper::Zlib,
                       file.name, static_cast<long long>(at));
    array.owned.insert(array.owned.end(), block.begin(), block.end());
  }
  array.adoptOwned();
}

void decodeAscii(const VtkXmlFile& file, const pugi::xml_node& node, DecodedArray& array,
                 std::size_t expectedValues) {
  const pugi::xml_node text = node.first_child();
  const std::string_view value = node.child_value();
  array.type = SampleType::F64;
  array.bigEndian = std::endian::native == std::endian::big;
  std::vector<double> values;
  values.reserve(std::min(expectedValues, value.size() / 2 + 1));
  const std::ptrdiff_t textOffset = text ? text.offset_debug() : node.offset_debug();
  TextCursor cursor(value, file.name);
  const long long firstLine =
      textOffset >= 0 ? file.lineAt(static_cast<std::size_t>(textOffset)) : 1;
  while (!cursor.atEnd()) {
    const long long line = firstLine + cursor.line() - 1;
    const std::string_view token = cursor.token();
    double v = 0.0;
    if (!TextCursor::parseNumber(token, v)) {
      throwAtLine(file.name, line,
                  describe(array) + ": bad value '" + std::string(token.substr(0, 40)) + "'");
    }
    if (values.size() == expectedValues) {
      throwAtLine(file.name, line,
                  describe(array) + ": more than the " + std::to_string(expectedValues) +
                      " values expected");
    }
    values.push_back(v);
  }
  array.owned.resize(values.size() * sizeof(double));
  if (!values.empty()) std::memcpy(array.owned.data(), values.data(), array.owned.size());
  array.adoptOwned();
}

}  // namespace

void parseVtkXml(VtkXmlFile& file, const char* expectedType) {
  const std::string_view text = file.buffer.text();
  std::string xml;
  const std::size_t tag = text.find("<AppendedData");
  if (tag == std::string_view::npos) {
    xml.assign(text);
  } else {
    const std::size_t tagEnd = text.find('>', tag);
    if (tagEnd == std::string_view::npos) file.failAt(tag, "unterminated <AppendedData> tag");
    const bool selfClosing = text[tagEnd - 1] == '/';
    xml.assign(text.substr(0, tagEnd + 1));
    xml += selfClosing ? "</VTKFile>" : "</AppendedData></VTKFile>";
    if (!selfClosing) {
      std::size_t marker = tagEnd + 1;
      while (marker < text.size() && TextCursor::isSpace(text[marker])) ++marker;
      if (marker == text.size() || text[marker] != '_') {
        file.failAt(marker, "expected '_' at the start of the appended data");
      }
      file.hasAppended = true;
      file.appendedBegin = marker + 1;
      file.appendedEnd = text.size();
    }
  }
  const pugi::xml_parse_result result =
      file.doc.load_buffer(xml.data(), xml.size(), pugi::parse_default, pugi::encoding_utf8);
  if (!result) {
    const auto offset = static_cast<std::size_t>(std::max<std::ptrdiff_t>(result.offset, 0));
    throwAtLine(file.name, file.lineAt(std::min(offset, text.size())),
                std::string("XML error: ") + result.description());
  }
  file.root = file.doc.child("VTKFile");
  if (!file.root) throwAtLine(file.name, 0, "no <VTKFile> element (not a VTK XML file)");
  const std::string type = file.root.attribute("type").as_string();
  if (type != expectedType) {
    file.failAtNode(file.root, "VTKFile type '" + type + "', expected '" + expectedType + "'");
  }
  const std::string byteOrder = file.root.attribute("byte_order").as_string("LittleEndian");
  if (byteOrder != "LittleEndian" && byteOrder != "BigEndian") {
    file.failAtNode(file.root, "unknown byte_order '" + byteOrder + "'");
  }
  file.bigEndian = byteOrder == "BigEndian";
  const std::string header = file.root.attribute("header_type").as_string("UInt32");
  if (header != "UInt32" && header != "UInt64") {
    file.failAtNode(file.root, "unknown header_type '" + header + "' (expected UInt32 or UInt64)");
  }
  file.headerUInt64 = header == "UInt64";
  const std::string compressor = file.root.attribute("compressor").as_string();
  if (!compressor.empty() && compressor != "vtkZLibDataCompressor") {
    file.failAtNode(
        file.root, "compressor '" + compressor + "' is not supported (only vtkZLibDataCompressor)");
  }
  file.zlib = !compressor.empty();
  if (file.hasAppended) {
    const pugi::xml_node appended = file.root.child("AppendedData");
    const std::string encoding = appended.attribute("encoding").as_string("raw");
    if (encoding != "raw" && encoding != "base64") {
      file.failAtNode(appended, "unknown AppendedData encoding '" + encoding + "'");
    }
    file.appendedBase64 = encoding == "base64";
    if (file.appendedBase64) {
      const std::size_t end = text.find('<', file.appendedBegin);
      if (end != std::string_view::npos) file.appendedEnd = end;
    }
  }
}

DecodedArray decodeDataArray(const VtkXmlFile& file, const pugi::xml_node& node, std::size_t tuples,
                             int requiredComponents) {
  DecodedArray array;
  array.name = node.attribute("Name").as_string();
  array.fileOffset = static_cast<std::size_t>(std::max<std::ptrdiff_t>(node.offset_debug(), 0));
  const std::string typeName = node.attribute("type").as_string();
  const auto type = sampleTypeOf(typeName);
  if (!type) file.failAtNode(node, describe(array) + ": unsupported type '" + typeName + "'");
  array.type = *type;
  array.declaredType = *type;
  array.bigEndian = file.bigEndian;
  const long long components = node.attribute("NumberOfComponents").as_llong(1);
  if (components < 1 || components > 64) {
    file.failAtNode(node,
                    describe(array) + ": bad NumberOfComponents " + std::to_string(components));
  }
  array.components = static_cast<int>(components);
  if (requiredComponents > 0 && array.components != requiredComponents) {
    file.failAtNode(node, describe(array) + ": " + std::to_string(array.components) +
                              " components, expected " + std::to_string(requiredComponents));
  }
  const std::size_t expected = tuples * static_cast<std::size_t>(array.components);
  const std::string format = node.attribute("format").as_string("ascii");
  if (format == "ascii") {
    decodeAscii(file, node, array, expected);
  } else if (format == "binary") {
    const pugi::xml_node text = node.first_child();
    const std::size_t errorBase = text && text.offset_debug() >= 0
                                      ? static_cast<std::size_t>(text.offset_debug())
                                      : array.fileOffset;
    ByteSource source(file, node.child_value(), 0, errorBase);
    decodeBinaryPayload(file, source, array);
  } else if (format == "appended") {
    if (!file.hasAppended)
      file.failAtNode(node, describe(array) + ": no <AppendedData> in the file");
    const long long offset = node.attribute("offset").as_llong(-1);
    if (offset < 0 || static_cast<std::size_t>(offset) >= file.appendedEnd - file.appendedBegin) {
      file.failAtNode(node, describe(array) + ": appended offset " + std::to_string(offset) +
                                " is outside the appended data");
    }
    const std::size_t begin = file.appendedBegin + static_cast<std::size_t>(offset);
    if (file.appendedBase64) {
      ByteSource source(file, file.buffer.text().substr(0, file.appendedEnd), begin, 0);
      decodeBinaryPayload(file, source, array);
    } else {
      ByteSource source(file, begin, file.appendedEnd);
      decodeBinaryPayload(file, source, array);
    }
  } else {
    file.failAtNode(node, describe(array) + ": unknown format '" + format + "'");
  }
  if (array.size % sampleBytes(array.type) != 0 || array.valueCount() != expected) {
    file.failAtNode(node, describe(array) + ": holds " + std::to_string(array.valueCount()) +
                              " values, expected " + std::to_string(expected) + " (" +
                              std::to_string(tuples) + " tuples of " +
                              std::to_string(array.components) + ")");
  }
  return array;
}

std::vector<float> toFloats(const DecodedArray& array) {
  std::vector<float> out(array.valueCount());
  decodeSamples(array.data, out.size(), array.type, array.bigEndian, out.data());
  return out;
}

std::string xmlEscaped(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace vf::detail
