#pragma once
// Image files and image comparison. OpenImageIO does the work in a module loaded on first use
// (image_io_module.h; the only file that includes OpenImageIO is image_io_oiio.cpp).
//
// Formats, chosen by extension:
// - .exr: 32-bit float RGBA exactly as rendered: premultiplied (EXR's own convention), lossless.
//   This is the format to compare methods with.
// - .png: 8-bit RGBA for viewing. PNG's convention is straight (unassociated) alpha, so the
//   premultiplied color is divided by alpha before quantizing; viewers then composite the image
//   correctly over any background. Values are written linearly (no sRGB curve) and clamped to
//   [0, 1]. Reading a PNG premultiplies again, so a round trip is exact up to 8-bit quantization
//   (|error| <= 1/255 per channel for colors <= alpha, which the emission-absorption model gives
//   whenever transfer-function colors are <= 1).
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include "engine/image.h"

namespace vf {

// True for the extensions writeImage understands (.png, .exr; case-insensitive).
bool isWritableImagePath(const std::filesystem::path& path);
// Throws UsageError naming the path unless isWritableImagePath(path).
void checkWritableImagePath(const std::filesystem::path& path);

// Writes atomically (temporary + rename): on failure the target is untouched. Throws DataError.
void writeImage(const Image& image, const std::filesystem::path& path);
// Writes straight to `path` (format by its extension); callers that stage several outputs use it
// with AtomicFile::temporaryPath(). Throws DataError.
void writeImageFile(const Image& image, const std::filesystem::path& path);

// Reads any format OpenImageIO knows into premultiplied RGBA (gray -> r = g = b, missing alpha
// -> 1). Throws DataError naming the file.
Image readImage(const std::filesystem::path& path);

struct ChannelError {
  double rmse = 0.0;    // sqrt(mean of squared differences)
  double psnr = 0.0;    // 20 log10(1 / rmse), peak value 1; +infinity when rmse == 0
  double maxAbs = 0.0;  // largest absolute difference
};

// Differences between two premultiplied RGBA images of the same size.
struct ImageComparison {
  int widthPx = 0;
  int heightPx = 0;
  ChannelError overall;                 // over all four channels
  std::array<ChannelError, 4> channel;  // r, g, b, a
  double tolerance = 0.0;
  int64_t pixelsOverTolerance = 0;  // pixels where some channel differs by more than tolerance
  int maxErrorX = 0;                // where the largest difference is
  int maxErrorY = 0;
};

// Throws DataError when the sizes differ (the names identify the images in the message).
ImageComparison compareImages(const Image& a, const Image& b, double tolerance,
                              const std::string& nameA = "A", const std::string& nameB = "B");

// A heat map of max-over-channels |a - b|, scaled so the largest difference is brightest
// (OpenImageIO's "inferno" map), written atomically like writeImage. Throws DataError.
void writeDiffImage(const Image& a, const Image& b, const std::filesystem::path& path);

}  // namespace vf
