// VTK XML files: .vtu (UnstructuredGrid) meshes and .vti (ImageData) volumes, with DataArrays in
// ascii, inline base64 ("binary") or appended (raw or base64) form, optionally zlib-compressed.
#include <pugixml.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "datasets/cell_tetrahedralize.h"
#include "datasets/mesh_io.h"
#include "datasets/reader_support.h"
#include "datasets/volume_decode.h"
#include "datasets/volume_io.h"
#include "engine/atomic_file.h"
#include "engine/error.h"

namespace vf {
namespace {

using detail::SampleType;

// The parsed XML of a VTK file and where its appended block lies in the file's bytes.
struct VtkXmlFile {
  std::string name;
  detail::FileBuffer buffer;
  pugi::xml_document doc;
  pugi::xml_node root;
  bool bigEndian = false;
  bool headerUInt64 = false;
  bool zlib = false;
  bool hasAppended = false;
  bool appendedBase64 = false;
  std::size_t appendedBegin = 0;  // first byte after the '_' marker
  std::size_t appendedEnd = 0;

  explicit VtkXmlFile(const std::filesystem::path& path) : name(path.string()), buffer(path) {}

  long long lineAt(std::size_t offset) const { return detail::lineOfOffset(buffer.text(), offset); }
  [[noreturn]] void failAt(std::size_t offset, const std::string& message) const {
    throwAtOffset(name, static_cast<long long>(offset), message);
  }
  [[noreturn]] void failAtNode(const pugi::xml_node& node, const std::string& message) const {
    const std::ptrdiff_t offset = node.offset_debug();
    throwAtLine(name, offset >= 0 ? lineAt(static_cast<std::size_t>(offset)) : 0, message);
  }
};

// Parses the XML part of the file. Appended raw data may hold any bytes, so the XML handed to
// pugixml stops at the <AppendedData> start tag and is closed artificially.
void parseXml(VtkXmlFile& file, const char* expectedType) {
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
      while (marker < text.size() && detail::TextCursor::isSpace(text[marker])) ++marker;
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
        if (detail::TextCursor::isSpace(c)) {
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

// One DataArray's values in the file's type and byte order (ascii values become native Float64,
// which holds every id up to 2^53 exactly).
struct DecodedArray {
  std::string name;
  SampleType type = SampleType::F32;
  SampleType declaredType = SampleType::F32;  // as named in the file, also for ascii data
  bool bigEndian = false;
  int components = 1;
  // The values: in `owned`, or for uncompressed appended raw data straight in the file buffer.
  std::vector<unsigned char> owned;
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t fileOffset = 0;

  void adoptOwned() {
    data = owned.data();
    size = owned.size();
  }
  std::size_t valueCount() const { return size / detail::sampleBytes(type); }
};

std::string describe(const DecodedArray& array) {
  return "DataArray '" + array.name + "'";
}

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
        detail::inflateExactly(data, size, static_cast<std::size_t>(expected),
                               detail::DeflateWrapper::Zlib, file.name, static_cast<long long>(at));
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
  detail::TextCursor cursor(value, file.name);
  const long long firstLine =
      textOffset >= 0 ? file.lineAt(static_cast<std::size_t>(textOffset)) : 1;
  while (!cursor.atEnd()) {
    const long long line = firstLine + cursor.line() - 1;
    const std::string_view token = cursor.token();
    double v = 0.0;
    if (!detail::TextCursor::parseNumber(token, v)) {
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

// Decodes a DataArray element holding `tuples` tuples of `requiredComponents` components (0: as
// many as the element says).
DecodedArray decodeArray(const VtkXmlFile& file, const pugi::xml_node& node, std::size_t tuples,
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
  if (array.size % detail::sampleBytes(array.type) != 0 || array.valueCount() != expected) {
    file.failAtNode(node, describe(array) + ": holds " + std::to_string(array.valueCount()) +
                              " values, expected " + std::to_string(expected) + " (" +
                              std::to_string(tuples) + " tuples of " +
                              std::to_string(array.components) + ")");
  }
  return array;
}

std::vector<float> toFloats(const DecodedArray& array) {
  std::vector<float> out(array.valueCount());
  detail::decodeSamples(array.data, out.size(), array.type, array.bigEndian, out.data());
  return out;
}

// Values [begin, begin + count) of an integer array (or of ascii values that are integers).
template <typename Out>
void integerRange(const VtkXmlFile& file, const pugi::xml_node& node, const DecodedArray& array,
                  std::size_t begin, std::size_t count, Out* out) {
  const bool ascii = node.attribute("format").as_string("ascii") == std::string_view("ascii");
  if (ascii) {
    for (std::size_t i = 0; i < count; ++i) {
      double v = 0.0;
      std::memcpy(&v, array.data + (begin + i) * sizeof(double), sizeof(double));
      if (v != std::floor(v) || !(std::fabs(v) < 9.0e15)) {
        file.failAtNode(node, describe(array) + ": value " + std::to_string(v) + " at index " +
                                  std::to_string(begin + i) + " is not an integer");
      }
      const auto wide = static_cast<long long>(v);
      out[i] = wide < static_cast<long long>(std::numeric_limits<Out>::min())
                   ? std::numeric_limits<Out>::min()
               : wide > static_cast<long long>(std::numeric_limits<Out>::max())
                   ? std::numeric_limits<Out>::max()
                   : static_cast<Out>(wide);
    }
    return;
  }
  if (!detail::isIntegerSample(array.type)) {
    file.failAtNode(node, describe(array) + ": must have an integer type, not " +
                              detail::sampleTypeName(array.type));
  }
  detail::decodeIntegers(array.data + begin * detail::sampleBytes(array.type), count, array.type,
                         array.bigEndian, out);
}

template <typename Out>
std::vector<Out> toIntegers(const VtkXmlFile& file, const pugi::xml_node& node,
                            const DecodedArray& array) {
  std::vector<Out> out(array.valueCount());
  integerRange(file, node, array, 0, out.size(), out.data());
  return out;
}

long long countAttribute(const VtkXmlFile& file, const pugi::xml_node& node, const char* name) {
  const pugi::xml_attribute attribute = node.attribute(name);
  if (!attribute) file.failAtNode(node, std::string("missing attribute ") + name);
  long long value = 0;
  const std::string_view text = attribute.value();
  if (!detail::TextCursor::parseNumber(text, value) || value < 0 ||
      value > std::numeric_limits<int32_t>::max()) {
    file.failAtNode(
        node, std::string(name) + " '" + std::string(text) + "' is not a count in [0, 2147483647]");
  }
  return value;
}

pugi::xml_node namedArray(const pugi::xml_node& parent, const char* name) {
  for (const pugi::xml_node& node : parent.children("DataArray")) {
    if (std::string_view(node.attribute("Name").as_string()) == name) return node;
  }
  return {};
}

// Appends one piece's cells as tets (vertex ids offset by `base`).
void readCells(const VtkXmlFile& file, const pugi::xml_node& piece, long long points,
               long long cells, int32_t base, std::vector<Tet>& tets) {
  const pugi::xml_node cellsNode = piece.child("Cells");
  if (!cellsNode) file.failAtNode(piece, "Piece has no <Cells>");
  const pugi::xml_node typesNode = namedArray(cellsNode, "types");
  const pugi::xml_node offsetsNode = namedArray(cellsNode, "offsets");
  const pugi::xml_node connectivityNode = namedArray(cellsNode, "connectivity");
  if (!typesNode || !offsetsNode || !connectivityNode) {
    file.failAtNode(cellsNode, "<Cells> needs DataArrays named connectivity, offsets and types");
  }
  const auto cellCount = static_cast<std::size_t>(cells);
  const DecodedArray typesArray = decodeArray(file, typesNode, cellCount, 1);
  const DecodedArray offsetsArray = decodeArray(file, offsetsNode, cellCount, 1);
  int64_t lastOffset = 0;
  if (cellCount > 0) integerRange(file, offsetsNode, offsetsArray, cellCount - 1, 1, &lastOffset);
  if (lastOffset < 0 || lastOffset > std::numeric_limits<int32_t>::max()) {
    file.failAtNode(offsetsNode, "DataArray 'offsets': last offset " + std::to_string(lastOffset) +
                                     " is not a valid connectivity size");
  }
  const auto connectivitySize = static_cast<std::size_t>(lastOffset);
  const DecodedArray connectivityArray = decodeArray(file, connectivityNode, connectivitySize, 1);

  // Meshes of tetrahedra only (as writeVtuMesh writes them) decode straight into the tets; the
  // check reads types and offsets in chunks rather than holding them all.
  bool allTets = detail::isIntegerSample(connectivityArray.type);
  constexpr std::size_t kChunk = 4096;
  std::array<int32_t, kChunk> typeChunk;
  std::array<int64_t, kChunk> offsetChunk;
  for (std::size_t c0 = 0; c0 < cellCount && allTets; c0 += kChunk) {
    const std::size_t n = std::min(kChunk, cellCount - c0);
    integerRange(file, typesNode, typesArray, c0, n, typeChunk.data());
    integerRange(file, offsetsNode, offsetsArray, c0, n, offsetChunk.data());
    for (std::size_t i = 0; i < n; ++i) {
      allTets = allTets && typeChunk[i] == detail::kVtkTetra &&
                offsetChunk[i] == 4 * static_cast<int64_t>(c0 + i + 1);
    }
  }
  if (allTets) {
    const std::size_t first = tets.size();
    tets.resize(first + cellCount);
    static_assert(sizeof(Tet) == 4 * sizeof(int32_t));  // decoded as one int32 array
    if (cellCount > 0) {
      detail::decodeIntegers(connectivityArray.data, 4 * cellCount, connectivityArray.type,
                             connectivityArray.bigEndian, tets[first].data());
    }
    for (std::size_t c = first; c < tets.size(); ++c) {
      for (int32_t& id : tets[c]) {
        if (id < 0 || id >= points) {
          file.failAtNode(connectivityNode, "cell " + std::to_string(c - first) + ": point index " +
                                                std::to_string(id) + " is out of range [0, " +
                                                std::to_string(points) + ")");
        }
        id += base;
      }
    }
    return;
  }
  const std::vector<int32_t> types = toIntegers<int32_t>(file, typesNode, typesArray);
  const std::vector<int64_t> offsets = toIntegers<int64_t>(file, offsetsNode, offsetsArray);
  const std::vector<int32_t> connectivity =
      toIntegers<int32_t>(file, connectivityNode, connectivityArray);

  tets.reserve(tets.size() + cellCount);
  int64_t start = 0;
  for (std::size_t c = 0; c < cellCount; ++c) {
    const int64_t end = offsets[c];
    if (end < start || end > static_cast<int64_t>(connectivity.size())) {
      file.failAtNode(offsetsNode, "DataArray 'offsets': cell " + std::to_string(c) + " ends at " +
                                       std::to_string(end) + ", outside [" + std::to_string(start) +
                                       ", " + std::to_string(connectivity.size()) + "]");
    }
    const int needed = detail::tetrahedralizedPointCount(types[c]);
    if (needed == 0) {
      file.failAtNode(
          typesNode, "cell " + std::to_string(c) + ": " + detail::unsupportedCellMessage(types[c]));
    }
    if (end - start != needed) {
      file.failAtNode(offsetsNode, "cell " + std::to_string(c) + " (" +
                                       detail::vtkCellTypeName(types[c]) + ") has " +
                                       std::to_string(end - start) + " points, expected " +
                                       std::to_string(needed));
    }
    int32_t ids[8];
    for (int i = 0; i < needed; ++i) {
      const int32_t id = connectivity[static_cast<std::size_t>(start + i)];
      if (id < 0 || id >= points) {
        file.failAtNode(connectivityNode, "cell " + std::to_string(c) + ": point index " +
                                              std::to_string(id) + " is out of range [0, " +
                                              std::to_string(points) + ")");
      }
      ids[i] = id + base;
    }
    detail::appendCellTets(types[c], ids, tets);
    start = end;
  }
}

std::vector<glm::vec3> readPoints(const VtkXmlFile& file, const pugi::xml_node& piece,
                                  long long points) {
  const pugi::xml_node node = piece.child("Points").child("DataArray");
  if (!node) file.failAtNode(piece, "Piece has no <Points> DataArray");
  const DecodedArray array = decodeArray(file, node, static_cast<std::size_t>(points), 3);
  std::vector<glm::vec3> positions(static_cast<std::size_t>(points));
  static_assert(sizeof(glm::vec3) == 3 * sizeof(float));  // decoded as one float array
  if (!positions.empty()) {
    detail::decodeSamples(array.data, 3 * positions.size(), array.type, array.bigEndian,
                          &positions[0].x);
  }
  for (std::size_t p = 0; p < positions.size(); ++p) {
    const glm::vec3& v = positions[p];
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
      file.failAtNode(node, "point " + std::to_string(p) + " has a non-finite coordinate");
    }
  }
  return positions;
}

void writeAll(std::FILE* stream, const void* data, std::size_t size, bool& ok) {
  if (ok && size > 0) ok = std::fwrite(data, 1, size, stream) == size;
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

std::array<double, 3> tripleAttribute(const VtkXmlFile& file, const pugi::xml_node& node,
                                      const char* name, double fallback) {
  std::array<double, 3> result{fallback, fallback, fallback};
  const pugi::xml_attribute attribute = node.attribute(name);
  if (!attribute) return result;
  detail::TextCursor cursor(attribute.value(), file.name);
  for (double& v : result) {
    const std::string_view token = cursor.token();
    if (!detail::TextCursor::parseNumber(token, v) || !std::isfinite(v)) {
      file.failAtNode(node, std::string("attribute ") + name + " '" + attribute.value() +
                                "' needs three finite numbers");
    }
  }
  return result;
}

std::array<long long, 6> extentAttribute(const VtkXmlFile& file, const pugi::xml_node& node,
                                         const char* name) {
  std::array<long long, 6> extent{};
  const pugi::xml_attribute attribute = node.attribute(name);
  if (!attribute) file.failAtNode(node, std::string("missing attribute ") + name);
  detail::TextCursor cursor(attribute.value(), file.name);
  for (int i = 0; i < 6; ++i) {
    const std::string_view token = cursor.token();
    long long& v = extent[static_cast<std::size_t>(i)];
    if (!detail::TextCursor::parseNumber(token, v) || std::llabs(v) > (1LL << 30)) {
      file.failAtNode(node, std::string("attribute ") + name + " '" + attribute.value() +
                                "' needs six integers");
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (extent[2 * axis + 1] < extent[2 * axis]) {
      file.failAtNode(node, std::string("attribute ") + name + " '" + attribute.value() +
                                "' is empty on axis " + std::to_string(axis));
    }
  }
  return extent;
}

}  // namespace

TetMesh readVtuMesh(const std::filesystem::path& path) {
  VtkXmlFile file(path);
  parseXml(file, "UnstructuredGrid");
  const pugi::xml_node grid = file.root.child("UnstructuredGrid");
  if (!grid) file.failAtNode(file.root, "no <UnstructuredGrid> element");
  TetMesh mesh;
  bool first = true;
  for (const pugi::xml_node& piece : grid.children("Piece")) {
    const long long points = countAttribute(file, piece, "NumberOfPoints");
    const long long cells = countAttribute(file, piece, "NumberOfCells");
    if (static_cast<long long>(mesh.positions.size()) + points >
        std::numeric_limits<int32_t>::max()) {
      file.failAtNode(piece, "more than 2147483647 points in all pieces");
    }
    const auto base = static_cast<int32_t>(mesh.positions.size());
    std::vector<glm::vec3> positions = readPoints(file, piece, points);

    std::vector<ScalarField> fields;
    for (const pugi::xml_node& node : piece.child("PointData").children("DataArray")) {
      if (node.attribute("NumberOfComponents").as_llong(1) != 1) continue;
      DecodedArray array = decodeArray(file, node, static_cast<std::size_t>(points), 1);
      std::string name = array.name.empty() ? "scalar" : array.name;
      fields.push_back({std::move(name), toFloats(array)});
    }
    if (first) {
      mesh.fields = std::move(fields);
    } else {
      // Later pieces must carry the same fields; their values are appended.
      if (fields.size() != mesh.fields.size()) {
        file.failAtNode(piece, "Piece has " + std::to_string(fields.size()) +
                                   " point fields, the first piece has " +
                                   std::to_string(mesh.fields.size()));
      }
      for (std::size_t f = 0; f < fields.size(); ++f) {
        if (fields[f].name != mesh.fields[f].name) {
          file.failAtNode(piece, "Piece field '" + fields[f].name +
                                     "' where the first piece has '" + mesh.fields[f].name + "'");
        }
        auto& values = mesh.fields[f].values;
        values.insert(values.end(), fields[f].values.begin(), fields[f].values.end());
      }
    }
    readCells(file, piece, points, cells, base, mesh.tets);
    if (mesh.positions.empty()) {
      mesh.positions = std::move(positions);
    } else {
      mesh.positions.insert(mesh.positions.end(), positions.begin(), positions.end());
    }
    first = false;
  }
  if (mesh.tets.empty()) file.failAtNode(grid, "the file holds no cells");
  if (mesh.tets.size() > static_cast<std::size_t>(std::numeric_limits<int32_t>::max())) {
    file.failAtNode(grid, "more than 2147483647 tetrahedra");
  }
  return mesh;
}

void writeVtuMesh(const TetMesh& mesh, const std::filesystem::path& path) {
  for (const ScalarField& field : mesh.fields) {
    if (field.values.size() != mesh.positions.size()) {
      throw DataError(path.string() + ": field '" + field.name + "' has " +
                      std::to_string(field.values.size()) + " values for " +
                      std::to_string(mesh.positions.size()) + " vertices");
    }
  }
  static_assert(std::endian::native == std::endian::little,
                "writeVtuMesh writes native bytes and labels them LittleEndian");
  const std::size_t points = mesh.positions.size();
  const std::size_t cells = mesh.tets.size();
  const bool wideOffsets =
      cells * 4 > static_cast<std::size_t>(std::numeric_limits<int32_t>::max());
  const std::size_t offsetBytes = wideOffsets ? 8 : 4;

  // Appended blocks in order: fields, points, connectivity, offsets, types; each is a UInt64
  // byte count followed by the bytes.
  std::vector<std::size_t> blockSizes;
  for (std::size_t f = 0; f < mesh.fields.size(); ++f) blockSizes.push_back(points * sizeof(float));
  blockSizes.push_back(points * 3 * sizeof(float));
  blockSizes.push_back(cells * 4 * sizeof(int32_t));
  blockSizes.push_back(cells * offsetBytes);
  blockSizes.push_back(cells);
  std::vector<std::size_t> blockOffsets;
  std::size_t offset = 0;
  for (const std::size_t size : blockSizes) {
    blockOffsets.push_back(offset);
    offset += 8 + size;
  }

  std::string xml;
  xml += "<?xml version=\"1.0\"?>\n";
  xml +=
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n";
  xml += "  <UnstructuredGrid>\n";
  xml += "    <Piece NumberOfPoints=\"" + std::to_string(points) + "\" NumberOfCells=\"" +
         std::to_string(cells) + "\">\n";
  std::size_t block = 0;
  xml += "      <PointData";
  if (!mesh.fields.empty()) xml += " Scalars=\"" + xmlEscaped(mesh.fields.front().name) + "\"";
  xml += ">\n";
  for (const ScalarField& field : mesh.fields) {
    xml += "        <DataArray type=\"Float32\" Name=\"" + xmlEscaped(field.name) +
           "\" format=\"appended\" offset=\"" + std::to_string(blockOffsets[block++]) + "\"/>\n";
  }
  xml += "      </PointData>\n";
  xml += "      <Points>\n";
  xml +=
      "        <DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" "
      "format=\"appended\" offset=\"" +
      std::to_string(blockOffsets[block++]) + "\"/>\n";
  xml += "      </Points>\n";
  xml += "      <Cells>\n";
  xml += "        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"" +
         std::to_string(blockOffsets[block++]) + "\"/>\n";
  xml += std::string("        <DataArray type=\"") + (wideOffsets ? "Int64" : "Int32") +
         "\" Name=\"offsets\" format=\"appended\" offset=\"" +
         std::to_string(blockOffsets[block++]) + "\"/>\n";
  xml += "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"" +
         std::to_string(blockOffsets[block++]) + "\"/>\n";
  xml += "      </Cells>\n";
  xml += "    </Piece>\n";
  xml += "  </UnstructuredGrid>\n";
  xml += "  <AppendedData encoding=\"raw\">\n   _";

  AtomicFile target(path);
  std::FILE* stream = std::fopen(target.temporaryPath().c_str(), "wb");
  if (stream == nullptr) throw DataError(path.string() + ": cannot write: " + std::strerror(errno));
  bool ok = true;
  writeAll(stream, xml.data(), xml.size(), ok);
  block = 0;
  const auto writeHeader = [&]() {
    const std::uint64_t size = blockSizes[block++];
    writeAll(stream, &size, sizeof(size), ok);
  };
  for (const ScalarField& field : mesh.fields) {
    writeHeader();
    writeAll(stream, field.values.data(), field.values.size() * sizeof(float), ok);
  }
  writeHeader();
  // glm::vec3 is three packed floats.
  static_assert(sizeof(glm::vec3) == 3 * sizeof(float));
  writeAll(stream, mesh.positions.data(), points * sizeof(glm::vec3), ok);
  writeHeader();
  static_assert(sizeof(Tet) == 4 * sizeof(int32_t));
  writeAll(stream, mesh.tets.data(), cells * sizeof(Tet), ok);
  writeHeader();
  constexpr std::size_t kChunk = 1 << 16;
  std::vector<unsigned char> chunk;
  for (std::size_t c = 0; c < cells; c += kChunk) {
    const std::size_t n = std::min(kChunk, cells - c);
    chunk.resize(n * offsetBytes);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint64_t end = 4 * (c + i + 1);
      if (wideOffsets) {
        std::memcpy(chunk.data() + 8 * i, &end, 8);
      } else {
        const auto narrow = static_cast<std::uint32_t>(end);
        std::memcpy(chunk.data() + 4 * i, &narrow, 4);
      }
    }
    writeAll(stream, chunk.data(), chunk.size(), ok);
  }
  writeHeader();
  chunk.assign(std::min(kChunk, cells), static_cast<unsigned char>(detail::kVtkTetra));
  for (std::size_t c = 0; c < cells; c += kChunk) {
    writeAll(stream, chunk.data(), std::min(kChunk, cells - c), ok);
  }
  const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
  writeAll(stream, tail.data(), tail.size(), ok);
  const bool closed = std::fclose(stream) == 0;
  if (!ok || !closed) throw DataError(path.string() + ": cannot write: " + std::strerror(errno));
  target.commit();
}

Volume readVtiVolume(const std::filesystem::path& path) {
  VtkXmlFile file(path);
  parseXml(file, "ImageData");
  const pugi::xml_node image = file.root.child("ImageData");
  if (!image) file.failAtNode(file.root, "no <ImageData> element");
  const std::array<long long, 6> whole = extentAttribute(file, image, "WholeExtent");
  const std::array<double, 3> origin = tripleAttribute(file, image, "Origin", 0.0);
  const std::array<double, 3> spacing = tripleAttribute(file, image, "Spacing", 1.0);
  if (const pugi::xml_attribute direction = image.attribute("Direction")) {
    detail::TextCursor cursor(direction.value(), file.name);
    for (int i = 0; i < 9; ++i) {
      double v = 0.0;
      if (!detail::TextCursor::parseNumber(cursor.token(), v) || v != (i % 4 == 0 ? 1.0 : 0.0)) {
        file.failAtNode(image,
                        std::string("Direction '") + direction.value() +
                            "' is not the identity (only axis-aligned volumes are supported)");
      }
    }
  }
  std::array<long long, 3> dims{};
  for (int axis = 0; axis < 3; ++axis) dims[axis] = whole[2 * axis + 1] - whole[2 * axis] + 1;
  const long long line =
      file.lineAt(static_cast<std::size_t>(std::max<std::ptrdiff_t>(image.offset_debug(), 0)));
  const std::size_t voxelCount = detail::checkedVoxelCount(dims, sizeof(float), file.name, line);

  // Decode every piece before allocating the volume, so its size is backed by real data.
  struct PieceData {
    std::array<long long, 6> extent;
    DecodedArray array;
  };
  std::vector<PieceData> pieces;
  std::size_t covered = 0;
  std::string fieldName;
  for (const pugi::xml_node& piece : image.children("Piece")) {
    const std::array<long long, 6> extent = extentAttribute(file, piece, "Extent");
    std::size_t count = 1;
    for (int axis = 0; axis < 3; ++axis) {
      if (extent[2 * axis] < whole[2 * axis] || extent[2 * axis + 1] > whole[2 * axis + 1]) {
        file.failAtNode(piece, "Piece Extent lies outside the WholeExtent");
      }
      count *= static_cast<std::size_t>(extent[2 * axis + 1] - extent[2 * axis] + 1);
    }
    const pugi::xml_node pointData = piece.child("PointData");
    const std::string wanted = pointData.attribute("Scalars").as_string();
    pugi::xml_node chosen;
    for (const pugi::xml_node& node : pointData.children("DataArray")) {
      const bool named = !wanted.empty() && wanted == node.attribute("Name").as_string();
      if (named || (!chosen && node.attribute("NumberOfComponents").as_llong(1) == 1))
        chosen = node;
      if (named) break;
    }
    if (!chosen) file.failAtNode(piece, "Piece has no one-component PointData array");
    PieceData data{extent, decodeArray(file, chosen, count, 1)};
    if (fieldName.empty()) fieldName = data.array.name;
    covered += count;
    if (covered > voxelCount)
      file.failAtNode(piece, "Pieces hold more points than the WholeExtent");
    pieces.push_back(std::move(data));
  }
  if (covered != voxelCount) {
    file.failAtNode(image, "Pieces hold " + std::to_string(covered) + " points, the WholeExtent " +
                               std::to_string(voxelCount));
  }

  Volume volume;
  volume.dims = {static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2])};
  volume.spacing = {spacing[0], spacing[1], spacing[2]};
  volume.origin = {origin[0] + static_cast<double>(whole[0]) * spacing[0],
                   origin[1] + static_cast<double>(whole[2]) * spacing[1],
                   origin[2] + static_cast<double>(whole[4]) * spacing[2]};
  volume.fieldName = fieldName.empty() ? "scalars" : fieldName;
  volume.sourceType = detail::closestScalarType(pieces.front().array.declaredType);
  volume.voxels.resize(voxelCount);
  for (const PieceData& piece : pieces) {
    const std::vector<float> values = toFloats(piece.array);
    const long long nx = piece.extent[1] - piece.extent[0] + 1;
    const long long ny = piece.extent[3] - piece.extent[2] + 1;
    const long long nz = piece.extent[5] - piece.extent[4] + 1;
    std::size_t source = 0;
    for (long long k = 0; k < nz; ++k) {
      for (long long j = 0; j < ny; ++j) {
        const auto x = static_cast<std::size_t>(piece.extent[0] - whole[0]);
        const auto y = static_cast<std::size_t>(piece.extent[2] - whole[2] + j);
        const auto z = static_cast<std::size_t>(piece.extent[4] - whole[4] + k);
        const std::size_t target =
            x + static_cast<std::size_t>(dims[0]) * (y + static_cast<std::size_t>(dims[1]) * z);
        std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(source), nx,
                    volume.voxels.begin() + static_cast<std::ptrdiff_t>(target));
        source += static_cast<std::size_t>(nx);
      }
    }
  }
  return volume;
}

}  // namespace vf
