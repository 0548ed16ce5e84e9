#include "engine/image_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include "engine/ascii_case.h"
#include "engine/atomic_file.h"
#include "engine/error.h"

namespace vf {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what,
                       const std::string& detail) {
  throw DataError(path.string() + ": " + what + (detail.empty() ? "" : ": " + detail));
}

uint8_t quantize(float v) {
  const float clamped = std::clamp(std::isfinite(v) ? v : 0.0f, 0.0f, 1.0f);
  return static_cast<uint8_t>(std::lround(clamped * 255.0f));
}

// 8-bit straight-alpha RGBA, as PNG defines it (see image_io.h).
std::vector<uint8_t> toStraight8(const Image& image) {
  std::vector<uint8_t> out(image.pixels.size() * 4);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const glm::vec4& p = image.pixels[i];
    const float scale = p.a > 0.0f ? 1.0f / p.a : 0.0f;
    out[4 * i + 0] = quantize(p.r * scale);
    out[4 * i + 1] = quantize(p.g * scale);
    out[4 * i + 2] = quantize(p.b * scale);
    out[4 * i + 3] = quantize(p.a);
  }
  return out;
}

OIIO::ImageBuf wrap(const Image& image) {
  const OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::FLOAT);
  // ImageBuf only reads through this pointer here (every use below is const).
  return OIIO::ImageBuf(spec, const_cast<glm::vec4*>(image.pixels.data()));
}

void requireSameSize(const Image& a, const Image& b, const std::string& nameA,
                     const std::string& nameB) {
  if (a.width != b.width || a.height != b.height) {
    throw DataError("images differ in size: " + nameA + " is " + std::to_string(a.width) + "x" +
                    std::to_string(a.height) + ", " + nameB + " is " + std::to_string(b.width) +
                    "x" + std::to_string(b.height));
  }
}

double psnrOf(double rmse) {
  return rmse > 0.0 ? -20.0 * std::log10(rmse) : std::numeric_limits<double>::infinity();
}

}  // namespace

bool isWritableImagePath(const std::filesystem::path& path) {
  const std::string ext = lowerExtension(path);
  return ext == ".png" || ext == ".exr";
}

void checkWritableImagePath(const std::filesystem::path& path) {
  if (!isWritableImagePath(path)) {
    throw UsageError(path.string() + ": output image must end in .png or .exr");
  }
}

void writeImageFile(const Image& image, const std::filesystem::path& path) {
  checkWritableImagePath(path);
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height) {
    fail(path, "cannot write an empty or malformed image", "");
  }
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) fail(path, "cannot write", OIIO::geterror());
  const bool png = lowerExtension(path) == ".png";
  OIIO::ImageSpec spec(image.width, image.height, 4,
                       png ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
  bool ok = false;
  if (png) {
    spec.attribute("oiio:UnassociatedAlpha", 1);  // already straight: OIIO must not convert
    const std::vector<uint8_t> bytes = toStraight8(image);
    ok = out->open(path.string(), spec) && out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
  } else {
    spec.attribute("compression", "zip");
    ok = out->open(path.string(), spec) &&
         out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
  }
  const std::string error = ok ? std::string() : out->geterror();
  if (!out->close() || !ok) fail(path, "cannot write", ok ? out->geterror() : error);
}

void writeImage(const Image& image, const std::filesystem::path& path) {
  checkWritableImagePath(path);
  AtomicFile file(path);
  writeImageFile(image, file.temporaryPath());
  file.commit();
}

Image readImage(const std::filesystem::path& path) {
  const bool png = lowerExtension(path) == ".png";
  OIIO::ImageSpec config;
  if (png) config.attribute("oiio:UnassociatedAlpha", 1);  // premultiplied below, in float
  auto in = OIIO::ImageInput::open(path.string(), &config);
  if (!in) fail(path, "cannot read image", OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  const int channels = spec.nchannels;
  if (spec.width <= 0 || spec.height <= 0 || channels < 1 || spec.depth > 1) {
    fail(path, "unsupported image layout", "");
  }
  const std::size_t pixelCount = static_cast<std::size_t>(spec.width) * spec.height;
  if (pixelCount > (std::size_t{1} << 31)) fail(path, "image too large", "");
  std::vector<float> raw(pixelCount * channels);
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data())) {
    fail(path, "cannot read image", in->geterror());
  }
  in->close();
  // Gray, gray + alpha, RGB, RGBA (extra channels ignored).
  const int alphaChannel = spec.alpha_channel >= 0            ? spec.alpha_channel
                           : (channels == 2 || channels >= 4) ? channels - 1
                                                              : -1;
  Image image(spec.width, spec.height);
  for (std::size_t i = 0; i < pixelCount; ++i) {
    const float* p = &raw[i * channels];
    const float a = alphaChannel >= 0 ? p[alphaChannel] : 1.0f;
    glm::vec4 v = channels >= 3 ? glm::vec4(p[0], p[1], p[2], a) : glm::vec4(p[0], p[0], p[0], a);
    if (png) v = glm::vec4(glm::vec3(v) * a, a);
    image.pixels[i] = v;
  }
  return image;
}

ImageComparison compareImages(const Image& a, const Image& b, double tolerance,
                              const std::string& nameA, const std::string& nameB) {
  requireSameSize(a, b, nameA, nameB);
  ImageComparison result;
  result.widthPx = a.width;
  result.heightPx = a.height;
  result.tolerance = tolerance;
  if (a.pixels.empty()) return result;
  const OIIO::ImageBuf bufA = wrap(a);
  const OIIO::ImageBuf bufB = wrap(b);
  const float threshold = static_cast<float>(tolerance);
  auto toError = [](const OIIO::ImageBufAlgo::CompareResults& r) {
    return ChannelError{r.rms_error, psnrOf(r.rms_error), r.maxerror};
  };
  OIIO::ROI roi = bufA.roi();
  const auto all = OIIO::ImageBufAlgo::compare(bufA, bufB, threshold, threshold, roi, 1);
  // OpenImageIO also flags `error` when some value exceeds the threshold; only an error without
  // failures means the comparison itself did not run.
  if (all.error && all.nfail == 0) throw DataError("cannot compare " + nameA + " and " + nameB);
  result.overall = toError(all);
  result.pixelsOverTolerance = static_cast<int64_t>(all.nfail);
  result.maxErrorX = all.maxx;
  result.maxErrorY = all.maxy;
  for (int c = 0; c < 4; ++c) {
    roi.chbegin = c;
    roi.chend = c + 1;
    result.channel[c] =
        toError(OIIO::ImageBufAlgo::compare(bufA, bufB, threshold, threshold, roi, 1));
  }
  return result;
}

void writeDiffImage(const Image& a, const Image& b, const std::filesystem::path& path) {
  requireSameSize(a, b, "A", "B");
  checkWritableImagePath(path);
  Image magnitude(a.width, a.height);
  float largest = 0.0f;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    const glm::vec4 d = glm::abs(a.pixels[i] - b.pixels[i]);
    const float m = std::max(std::max(d.r, d.g), std::max(d.b, d.a));
    magnitude.pixels[i] = glm::vec4(m);
    largest = std::max(largest, m);
  }
  if (largest > 0.0f) {
    for (glm::vec4& p : magnitude.pixels) p /= largest;
  }
  const OIIO::ImageBuf heat = OIIO::ImageBufAlgo::color_map(wrap(magnitude), 0, "inferno");
  if (heat.has_error()) throw DataError(path.string() + ": cannot build diff: " + heat.geterror());
  Image out(a.width, a.height);
  std::vector<float> rgb(static_cast<std::size_t>(a.width) * a.height * 3);
  heat.get_pixels(heat.roi(), OIIO::TypeDesc::FLOAT, rgb.data());
  for (std::size_t i = 0; i < out.pixels.size(); ++i) {
    out.pixels[i] = glm::vec4(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2], 1.0f);
  }
  writeImage(out, path);
}

}  // namespace vf
