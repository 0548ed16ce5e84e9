// `volflow compare A B`: differences of two images in premultiplied RGBA, as one JSON object.
#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "engine/error.h"
#include "engine/image_io.h"

namespace vf::app {
namespace {

using Json = nlohmann::json;

struct CompareArgs {
  std::string a;
  std::string b;
  std::string diff;
  double tolerance = 1e-4;
};

// JSON has no infinity: identical images report PSNR as the string "inf".
Json psnrJson(double psnr) {
  return std::isfinite(psnr) ? Json(psnr) : Json("inf");
}

Json channelJson(const ChannelError& e) {
  return {{"rmse", e.rmse}, {"psnr", psnrJson(e.psnr)}, {"max_abs", e.maxAbs}};
}

void runCompare(const CompareArgs& args) {
  if (!(args.tolerance >= 0.0) || !std::isfinite(args.tolerance)) {
    throw UsageError("--tolerance must be a finite number >= 0");
  }
  if (!args.diff.empty()) checkWritableImagePath(args.diff);
  const Image a = readImage(args.a);
  const Image b = readImage(args.b);
  const ImageComparison c = compareImages(a, b, args.tolerance, args.a, args.b);
  if (!args.diff.empty()) writeDiffImage(a, b, args.diff);
  Json j;
  j["a"] = args.a;
  j["b"] = args.b;
  j["width"] = c.widthPx;
  j["height"] = c.heightPx;
  j["rmse"] = c.overall.rmse;
  j["psnr"] = psnrJson(c.overall.psnr);
  j["max_abs"] = c.overall.maxAbs;
  j["max_abs_pixel"] = {c.maxErrorX, c.maxErrorY};
  j["tolerance"] = c.tolerance;
  j["pixels_over_tolerance"] = c.pixelsOverTolerance;
  j["identical"] = c.overall.maxAbs == 0.0;
  j["channels"] = {{"r", channelJson(c.channel[0])},
                   {"g", channelJson(c.channel[1])},
                   {"b", channelJson(c.channel[2])},
                   {"a", channelJson(c.channel[3])}};
  if (!args.diff.empty()) j["diff"] = args.diff;
  std::cout << j.dump(2) << "\n";
}

}  // namespace

void addCompareCommand(CLI::App& root) {
  auto args = std::make_shared<CompareArgs>();
  auto* sub = root.add_subcommand(
      "compare",
      "Compare two images in premultiplied RGBA: prints one JSON object with RMSE, PSNR (dB, "
      "peak 1; the string \"inf\" for identical images), max absolute error, per channel and "
      "overall, and the pixels where some channel differs by more than the tolerance. Exit 1 "
      "if the sizes differ.");
  sub->add_option("A", args->a, "First image (.exr for exact values, or .png)")->required();
  sub->add_option("B", args->b, "Second image")->required();
  sub->add_option("--diff", args->diff,
                  "Write a heat map of max-over-channels |A - B| (brightest = largest)");
  sub->add_option("--tolerance", args->tolerance,
                  "Per-channel difference above which a pixel counts as over (default 1e-4)");
  sub->callback([args] { runCompare(*args); });
}

}  // namespace vf::app
