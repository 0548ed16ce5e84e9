// The image I/O module (volflow_image_io.so): the one file that includes OpenImageIO. It is not
// part of vf_engine; engine/image_io.cpp loads it on first use (see image_io_module.h).
#include <algorithm>
#include <cmath>
#include <exception>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <glm/vec3.hpp>

#include "engine/image_io_module.h"

namespace {

using vf::Image;
using vf::image_io_module::CompareResult;

constexpr int kPngFilterSub = 0x10;  // libpng's PNG_FILTER_SUB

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

bool lowerEndsWith(const std::string& path, const std::string& suffix) {
  if (path.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    const char c = path[path.size() - suffix.size() + i];
    if (static_cast<char>(std::tolower(static_cast<unsigned char>(c))) != suffix[i]) return false;
  }
  return true;
}

// Runs `body`, turning any exception into `false` and its message: nothing may unwind into the
// engine, whose exception types this module does not know.
template <typename Body>
bool guarded(std::string& error, Body&& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
    error = "unknown error in the image I/O module";
  }
  return false;
}

bool writeFile(const Image& image, const std::string& path, bool png, std::string& error) {
  return guarded(error, [&] {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
      error = OIIO::geterror();
      return false;
    }
    OIIO::ImageSpec spec(image.width, image.height, 4,
                         png ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
    bool ok = false;
    if (png) {
      spec.attribute("oiio:UnassociatedAlpha", 1);  // already straight: OIIO must not convert
      // zlib's fastest level with the "sub" row filter: on a 1024^2 render about 6x faster to
      // write than libpng's defaults (level 6, adaptive filters), for a file about 1.4x larger.
      spec.attribute("png:compressionLevel", 1);
      spec.attribute("png:filter", kPngFilterSub);
      const std::vector<uint8_t> bytes = toStraight8(image);
      ok = out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    } else {
      spec.attribute("compression", "zip");
      ok = out->open(path, spec) && out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
    }
    if (!ok) error = out->geterror();
    const bool closed = out->close();
    if (ok && !closed) error = out->geterror();
    return ok && closed;
  });
}

bool readFile(const std::string& path, Image& image, std::string& error) {
  return guarded(error, [&] {
    const bool png = lowerEndsWith(path, ".png");
    OIIO::ImageSpec config;
    if (png) config.attribute("oiio:UnassociatedAlpha", 1);  // premultiplied below, in float
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) {
      error = OIIO::geterror();
      return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    const int channels = spec.nchannels;
    if (spec.width <= 0 || spec.height <= 0 || channels < 1 || spec.depth > 1) {
      error = "unsupported image layout";
      return false;
    }
    const std::size_t pixelCount = static_cast<std::size_t>(spec.width) * spec.height;
    if (pixelCount > (std::size_t{1} << 31)) {
      error = "image too large";
      return false;
    }
    std::vector<float> raw(pixelCount * channels);
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data())) {
      error = in->geterror();
      return false;
    }
    in->close();
    // Gray, gray + alpha, RGB, RGBA (extra channels ignored).
    const int alphaChannel = spec.alpha_channel >= 0            ? spec.alpha_channel
                             : (channels == 2 || channels >= 4) ? channels - 1
                                                                : -1;
    image = Image(spec.width, spec.height);
    for (std::size_t i = 0; i < pixelCount; ++i) {
      const float* p = &raw[i * channels];
      const float a = alphaChannel >= 0 ? p[alphaChannel] : 1.0f;
      glm::vec4 v = channels >= 3 ? glm::vec4(p[0], p[1], p[2], a) : glm::vec4(p[0], p[0], p[0], a);
      if (png) v = glm::vec4(glm::vec3(v) * a, a);
      image.pixels[i] = v;
    }
    return true;
  });
}

bool compare(const Image& a, const Image& b, float threshold, int channelBegin, int channelEnd,
             CompareResult& result, std::string& error) {
  return guarded(error, [&] {
    const OIIO::ImageBuf bufA = wrap(a);
    const OIIO::ImageBuf bufB = wrap(b);
    OIIO::ROI roi = bufA.roi();
    roi.chbegin = channelBegin;
    roi.chend = channelEnd;
    const auto r = OIIO::ImageBufAlgo::compare(bufA, bufB, threshold, threshold, roi, 1);
    // OpenImageIO also flags `error` when some value exceeds the threshold; only an error without
    // failures means the comparison itself did not run.
    if (r.error && r.nfail == 0) {
      error = "the comparison did not run";
      return false;
    }
    result = CompareResult{r.rms_error, r.maxerror, static_cast<int64_t>(r.nfail), r.maxx, r.maxy};
    return true;
  });
}

bool infernoMap(const Image& magnitude, std::vector<float>& rgb, std::string& error) {
  return guarded(error, [&] {
    const OIIO::ImageBuf heat = OIIO::ImageBufAlgo::color_map(wrap(magnitude), 0, "inferno");
    if (heat.has_error()) {
      error = heat.geterror();
      return false;
    }
    rgb.assign(static_cast<std::size_t>(magnitude.width) * magnitude.height * 3, 0.0f);
    return heat.get_pixels(heat.roi(), OIIO::TypeDesc::FLOAT, rgb.data());
  });
}

constexpr vf::image_io_module::Entries kEntries{vf::image_io_module::kAbiVersion, writeFile,
                                                readFile, compare, infernoMap};

}  // namespace

extern "C" __attribute__((visibility("default"))) const vf::image_io_module::Entries*
volflow_image_io_entries() {
  return &kEntries;
}
