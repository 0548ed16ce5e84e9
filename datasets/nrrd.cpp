// NRRD reader (teem's format, http://teem.sourceforge.net/nrrd/format.html): attached (.nrrd) and
// detached (.nhdr) headers; raw, gzip, ascii and hex encodings; one file, a numbered series
// ("data file: slices/quarter.%d 1 93 1") or a LIST of files. Scalar volumes of 1 to 3 axes.
// The volume grid is axis-aligned: "space directions" contribute their lengths as spacings.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "datasets/file_read.h"
#include "datasets/header_text.h"
#include "datasets/nrrd_header.h"
#include "datasets/volume_decode.h"
#include "datasets/volume_io.h"
#include "engine/error.h"

namespace vf {
namespace {

using detail::NrrdEncoding;
using detail::NrrdHeader;
using detail::SampleType;
using detail::splitBlanks;
using detail::trimBlanks;

struct DataSource {
  std::filesystem::path path;
  bool attached = false;  // data follows the header in the same file
};

struct FilePlan {
  std::vector<DataSource> sources;
  std::size_t samplesPerFile = 0;
};

// Resolves the data file field (one file, a numbered series or a LIST) into files.
FilePlan planFiles(const NrrdHeader& h, const std::filesystem::path& headerPath,
                   std::size_t totalSamples) {
  const std::string file = headerPath.string();
  FilePlan plan;
  if (h.dataFile.empty()) {
    if (!h.endedByBlankLine) {
      throwAtLine(file, h.headerLines,
                  "no 'data file' field and no blank line before attached data");
    }
    plan.sources.push_back({headerPath, true});
    plan.samplesPerFile = totalSamples;
    return plan;
  }
  const std::filesystem::path base = headerPath.parent_path();
  auto resolve = [&](std::string_view name) {
    const std::filesystem::path p{std::string(name)};
    return p.is_absolute() ? p : base / p;
  };
  const auto words = splitBlanks(h.dataFile);
  long long subdim = h.dimension - 1;
  bool multiple = false;
  if (words[0] == "LIST") {
    if (words.size() > 2) throwAtLine(file, h.dataFileLine, "expected 'LIST [subdim]'");
    if (words.size() == 2)
      subdim = detail::nrrdIntegerField(words[1], file, h.dataFileLine, "data file");
    if (h.listFiles.empty()) throwAtLine(file, h.dataFileLine, "LIST names no files");
    for (const auto& name : h.listFiles) plan.sources.push_back({resolve(name), false});
    multiple = true;
  } else if (words.size() >= 4 && words[0].find('%') != std::string_view::npos) {
    long long first = 0;
    long long last = 0;
    long long step = 0;
    if (!detail::parseNrrdInteger(words[1], first) || !detail::parseNrrdInteger(words[2], last) ||
        !detail::parseNrrdInteger(words[3], step) || words.size() > 5) {
      throwAtLine(file, h.dataFileLine,
                  "expected 'data file: <format> <min> <max> <step> [subdim]'");
    }
    if (words.size() == 5)
      subdim = detail::nrrdIntegerField(words[4], file, h.dataFileLine, "data file");
    if (step == 0 || (last - first) / step < 0) {
      throwAtLine(file, h.dataFileLine,
                  "step " + std::to_string(step) + " does not lead from " + std::to_string(first) +
                      " to " + std::to_string(last));
    }
    const unsigned long long count = static_cast<unsigned long long>((last - first) / step) + 1;
    if (count > totalSamples) {
      throwAtLine(
          file, h.dataFileLine,
          std::to_string(count) + " data files for " + std::to_string(totalSamples) + " samples");
    }
    std::string name;
    for (unsigned long long i = 0; i < count; ++i) {
      const long long index = first + static_cast<long long>(i) * step;
      if (!detail::formatNumberedName(words[0], index, name)) {
        throwAtLine(
            file, h.dataFileLine,
            "unsupported file name pattern '" + std::string(words[0]) + "' (one %d, %Nd or %0Nd)");
      }
      plan.sources.push_back({resolve(name), false});
    }
    multiple = true;
  } else {
    plan.sources.push_back({resolve(h.dataFile), false});
  }
  if (!multiple) {
    plan.samplesPerFile = totalSamples;
    return plan;
  }
  if (subdim < 1 || subdim > h.dimension) {
    throwAtLine(
        file, h.dataFileLine,
        "subdim " + std::to_string(subdim) + " is outside 1.." + std::to_string(h.dimension));
  }
  // Each file holds the first `subdim` axes; the files together span the remaining ones.
  std::size_t perFile = 1;
  for (long long axis = 0; axis < subdim; ++axis) {
    perFile *= static_cast<std::size_t>(h.sizes[static_cast<std::size_t>(axis)]);
  }
  if (perFile * plan.sources.size() != totalSamples) {
    throwAtLine(file, h.dataFileLine,
                std::to_string(plan.sources.size()) + " data files of " + std::to_string(perFile) +
                    " samples each do not make the " + std::to_string(totalSamples) +
                    " samples of 'sizes'");
  }
  plan.samplesPerFile = perFile;
  return plan;
}

// Byte offset just past `lines` newlines from `start`, or npos.
std::size_t skipLines(const std::vector<unsigned char>& bytes, std::size_t start, long long lines) {
  std::size_t pos = start;
  for (long long i = 0; i < lines; ++i) {
    const auto it = std::find(bytes.begin() + static_cast<std::ptrdiff_t>(pos), bytes.end(), '\n');
    if (it == bytes.end()) return std::string::npos;
    pos = static_cast<std::size_t>(it - bytes.begin()) + 1;
  }
  return pos;
}

bool hexValue(unsigned char c, unsigned& v) {
  if (c >= '0' && c <= '9') {
    v = c - '0';
  } else if (c >= 'a' && c <= 'f') {
    v = c - 'a' + 10u;
  } else if (c >= 'A' && c <= 'F') {
    v = c - 'A' + 10u;
  } else {
    return false;
  }
  return true;
}

// Appends one data file's samples to `voxels`.
void readSource(const NrrdHeader& h, const DataSource& source,
                const std::vector<unsigned char>& own, std::size_t sampleCount,
                const std::string& headerFile, std::vector<float>& voxels) {
  const std::vector<unsigned char> loaded =
      source.attached ? std::vector<unsigned char>{} : detail::readWholeFile(source.path);
  const std::vector<unsigned char>& bytes = source.attached ? own : loaded;
  const std::string file = source.path.string();
  const std::size_t start = source.attached ? h.headerBytes : 0;
  const long long startLine = source.attached ? h.headerLines + 1 : 1;
  const std::size_t elemBytes = detail::sampleBytes(*h.type);
  const std::size_t needBytes = sampleCount * elemBytes;

  std::size_t pos = skipLines(bytes, start, h.lineSkip);
  if (pos == std::string::npos) {
    throwAtOffset(file, static_cast<long long>(bytes.size()),
                  "'line skip' " + std::to_string(h.lineSkip) + " passes the end of the file");
  }
  const std::size_t base = voxels.size();

  if (*h.encoding == NrrdEncoding::Gzip) {
    if (h.byteSkip < 0)
      throwAtLine(headerFile, h.byteSkipLine, "'byte skip: -1' needs raw encoding");
    const std::size_t skip = static_cast<std::size_t>(h.byteSkip);
    const auto inflated =
        detail::inflateExactly(bytes.data() + pos, bytes.size() - pos, skip + needBytes,
                               detail::DeflateWrapper::Gzip, file, static_cast<long long>(pos));
    voxels.resize(base + sampleCount);
    detail::decodeSamples(inflated.data() + skip, sampleCount, *h.type, h.bigEndian.value_or(false),
                          voxels.data() + base);
    return;
  }
  if (h.byteSkip == -1) {
    if (*h.encoding != NrrdEncoding::Raw) {
      throwAtLine(headerFile, h.byteSkipLine, "'byte skip: -1' needs raw encoding");
    }
    if (bytes.size() - pos < needBytes) {
      throwAtOffset(file, static_cast<long long>(bytes.size()),
                    "file holds " + std::to_string(bytes.size() - pos) +
                        " data bytes, 'sizes' of " + h.typeName + " need " +
                        std::to_string(needBytes));
    }
    pos = bytes.size() - needBytes;
  } else {
    const std::size_t skip = static_cast<std::size_t>(h.byteSkip);
    if (bytes.size() - pos < skip) {
      throwAtOffset(file, static_cast<long long>(bytes.size()),
                    "'byte skip' " + std::to_string(skip) + " passes the end of the file");
    }
    pos += skip;
  }
  const std::size_t available = bytes.size() - pos;

  switch (*h.encoding) {
    case NrrdEncoding::Raw:
      if (available < needBytes) {
        throwAtOffset(file, static_cast<long long>(bytes.size()),
                      "data truncated: " + std::to_string(available) + " bytes from byte offset " +
                          std::to_string(pos) + ", 'sizes' of " + h.typeName + " need " +
                          std::to_string(needBytes));
      }
      voxels.resize(base + sampleCount);
      detail::decodeSamples(bytes.data() + pos, sampleCount, *h.type, h.bigEndian.value_or(false),
                            voxels.data() + base);
      return;
    case NrrdEncoding::Ascii: {
      // Every value takes at least one character and one separator.
      if (available / 2 + 1 < sampleCount) {
        throwAtOffset(file, static_cast<long long>(bytes.size()),
                      "data truncated: " + std::to_string(available) + " bytes cannot hold " +
                          std::to_string(sampleCount) + " ascii values");
      }
      voxels.resize(base + sampleCount);
      const std::string_view text(reinterpret_cast<const char*>(bytes.data() + pos), available);
      const long long line =
          startLine + std::count(bytes.begin() + static_cast<std::ptrdiff_t>(start),
                                 bytes.begin() + static_cast<std::ptrdiff_t>(pos), '\n');
      detail::parseAsciiSamples(text, sampleCount, voxels.data() + base, file, line);
      return;
    }
    case NrrdEncoding::Hex: {
      if (available / 2 < needBytes) {
        throwAtOffset(file, static_cast<long long>(bytes.size()),
                      "data truncated: " + std::to_string(available) + " bytes cannot hold " +
                          std::to_string(needBytes) + " hex-encoded bytes");
      }
      std::vector<unsigned char> decoded(needBytes);
      std::size_t p = pos;
      for (std::size_t i = 0; i < needBytes; ++i) {
        unsigned digits[2] = {0, 0};
        for (unsigned& digit : digits) {
          while (p < bytes.size() && std::isspace(bytes[p])) ++p;
          if (p == bytes.size()) {
            throwAtOffset(file, static_cast<long long>(p),
                          "hex data ends after " + std::to_string(i) + " of " +
                              std::to_string(needBytes) + " bytes");
          }
          if (!hexValue(bytes[p], digit)) {
            throwAtOffset(file, static_cast<long long>(p), "bad hex digit");
          }
          ++p;
        }
        decoded[i] = static_cast<unsigned char>(digits[0] * 16 + digits[1]);
      }
      voxels.resize(base + sampleCount);
      detail::decodeSamples(decoded.data(), sampleCount, *h.type, h.bigEndian.value_or(false),
                            voxels.data() + base);
      return;
    }
    case NrrdEncoding::Gzip:
      return;
  }
}

// The header's checks and the volume's geometry (no voxels); `total` gets the sample count.
Volume checkedGeometry(const NrrdHeader& h, const std::string& file, std::size_t& total) {
  if (h.dimension == 0) throwAtLine(file, 0, "no 'dimension' field");
  if (!h.type) throwAtLine(file, 0, "no 'type' field");
  if (h.sizes.empty()) throwAtLine(file, 0, "no 'sizes' field");
  if (!h.encoding) throwAtLine(file, 0, "no 'encoding' field");
  const std::size_t elemBytes = detail::sampleBytes(*h.type);
  if (elemBytes > 1 && *h.encoding != NrrdEncoding::Ascii && !h.bigEndian) {
    throwAtLine(file, h.typeLine, "type '" + h.typeName + "' needs an 'endian' field");
  }

  std::array<long long, 3> dims{1, 1, 1};
  for (int axis = 0; axis < h.dimension; ++axis) {
    dims[static_cast<std::size_t>(axis)] = h.sizes[static_cast<std::size_t>(axis)];
  }
  total = detail::checkedVoxelCount(dims, elemBytes, file, h.sizesLine);

  Volume volume;
  volume.dims =
      glm::ivec3(static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2]));
  for (std::size_t axis = 0; axis < h.spacings.size(); ++axis) {
    const double s = h.spacings[axis];
    if (!(s > 0.0) || !std::isfinite(s)) {
      throwAtLine(file, h.spacingsLine,
                  "spacing on axis " + std::to_string(axis) + " must be positive and finite");
    }
    volume.spacing[static_cast<int>(axis)] = s;
  }
  volume.origin = h.origin;
  volume.sourceType = detail::closestScalarType(*h.type);
  if (!h.content.empty()) volume.fieldName = h.content;
  return volume;
}

// The plan's data files, each checked to exist.
FilePlan checkedPlan(const NrrdHeader& h, const std::filesystem::path& path, std::size_t total) {
  FilePlan plan = planFiles(h, path, total);
  for (const DataSource& source : plan.sources) {
    if (!source.attached) {
      std::error_code error;
      if (!std::filesystem::is_regular_file(source.path, error)) {
        throwAtLine(path.string(), h.dataFileLine,
                    "data file '" + source.path.string() + "' not found");
      }
    }
  }
  return plan;
}

// Raw data without line skips: refuses, before reading or allocating anything, files that cannot
// hold the sizes; returns the first file's size.
std::uintmax_t checkRawSizes(const NrrdHeader& h, const FilePlan& plan) {
  const std::size_t needBytes = plan.samplesPerFile * detail::sampleBytes(*h.type);
  std::uintmax_t firstSize = 0;
  for (const DataSource& source : plan.sources) {
    const std::uintmax_t size = detail::fileSizeOrThrow(source.path);
    if (&source == &plan.sources.front()) firstSize = size;
    const std::uintmax_t start = (source.attached ? h.headerBytes : 0) +
                                 static_cast<std::uintmax_t>(std::max(0LL, h.byteSkip));
    if (size < start || size - start < needBytes) {
      throwAtOffset(source.path.string(), static_cast<long long>(size),
                    "data truncated: 'sizes' of " + h.typeName + " need " +
                        std::to_string(needBytes) + " bytes from byte offset " +
                        std::to_string(start) + ", the file has " + std::to_string(size));
    }
  }
  return firstSize;
}

// The header's bytes: up to and including the blank line that ends it (as parseHeader reads
// it), or the whole file when it has none (a detached header). Read in growing pieces, so that
// attached data is not read.
std::vector<unsigned char> headerOnly(const std::filesystem::path& path) {
  const std::uintmax_t size = detail::fileSizeOrThrow(path);
  std::size_t want = std::size_t{64} << 10;
  while (true) {
    const auto n = static_cast<std::size_t>(std::min<std::uintmax_t>(size, want));
    std::vector<unsigned char> head = detail::readFileRange(path, 0, n);
    const std::string_view text(reinterpret_cast<const char*>(head.data()), head.size());
    std::size_t pos = 0;
    for (long long line = 1;; ++line) {
      const std::size_t newline = text.find('\n', pos);
      if (newline == std::string_view::npos) break;
      std::string_view raw = text.substr(pos, newline - pos);
      if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
      pos = newline + 1;
      if (line > 1 && raw.empty()) {
        head.resize(pos);
        return head;
      }
    }
    if (n == size) return head;
    want *= 4;
  }
}

}  // namespace

namespace detail {

std::optional<RawSampleRun> nrrdSampleRun(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::vector<unsigned char> bytes = headerOnly(path);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const NrrdHeader h = detail::parseNrrdHeader(text, file);
  std::size_t total = 0;
  RawSampleRun run;
  run.geometry = checkedGeometry(h, file, total);
  if (*h.encoding != NrrdEncoding::Raw || h.lineSkip != 0) return std::nullopt;
  const FilePlan plan = checkedPlan(h, path, total);
  if (plan.sources.size() != 1) return std::nullopt;
  const std::uintmax_t size = checkRawSizes(h, plan);
  const DataSource& source = plan.sources.front();
  const std::uintmax_t needBytes = total * sampleBytes(*h.type);
  run.file = source.path;
  run.offset = h.byteSkip == -1 ? size - needBytes
                                : (source.attached ? h.headerBytes : 0) +
                                      static_cast<std::uintmax_t>(h.byteSkip);
  run.type = *h.type;
  run.bigEndian = h.bigEndian.value_or(false);
  return run;
}

}  // namespace detail

Volume readNrrdVolume(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::vector<unsigned char> bytes = detail::readWholeFile(path);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const NrrdHeader h = detail::parseNrrdHeader(text, file);
  std::size_t total = 0;
  Volume volume = checkedGeometry(h, file, total);
  const FilePlan plan = checkedPlan(h, path, total);
  if (*h.encoding == NrrdEncoding::Raw && h.lineSkip == 0) {
    checkRawSizes(h, plan);
    volume.voxels.reserve(total);
  }
  for (const DataSource& source : plan.sources) {
    readSource(h, source, bytes, plan.samplesPerFile, file, volume.voxels);
  }
  return volume;
}

}  // namespace vf
