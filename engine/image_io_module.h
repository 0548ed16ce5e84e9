#pragma once
// The boundary between vf_engine and the image I/O module. OpenImageIO and the ~260 shared
// libraries it pulls in cost a start-up of ~0.15 s in the dynamic loader, so they live in a
// separate shared module (image_io_oiio.cpp, built as volflow_image_io.so) that image_io.cpp loads
// on the first image read, write or comparison. Nothing throws across the boundary: every entry
// returns false with a message in `error`. Both sides are built from this header by one build, so
// the C++ types are passed as they are; `abiVersion` catches a module left from another build.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/image.h"

namespace vf::image_io_module {

inline constexpr int kAbiVersion = 1;
inline constexpr const char* kFileName = "volflow_image_io.so";
inline constexpr const char* kEntrySymbol = "volflow_image_io_entries";

struct CompareResult {
  double rmsError = 0.0;
  double maxError = 0.0;
  int64_t failures = 0;  // pixels where some channel of [channelBegin, channelEnd) differs more
  int maxX = 0;
  int maxY = 0;
};

struct Entries {
  int abiVersion;
  // Writes `image` to `path` as 8-bit straight-alpha PNG (png) or float premultiplied EXR.
  bool (*writeFile)(const Image& image, const std::string& path, bool png, std::string& error);
  // Reads any format OpenImageIO knows into premultiplied RGBA (see image_io.h).
  bool (*readFile)(const std::string& path, Image& image, std::string& error);
  bool (*compare)(const Image& a, const Image& b, float threshold, int channelBegin, int channelEnd,
                  CompareResult& result, std::string& error);
  // OpenImageIO's "inferno" map of channel 0 of `magnitude` (values in [0, 1]), as RGB floats.
  bool (*infernoMap)(const Image& magnitude, std::vector<float>& rgb, std::string& error);
};

}  // namespace vf::image_io_module

extern "C" const vf::image_io_module::Entries* volflow_image_io_entries();
