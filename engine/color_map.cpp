// ParaView colour maps: preset JSON, evaluation in the preset's colour space, and sampling into
// the piecewise-linear nodes of a TransferFunction.
#include "engine/color_map.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <numbers>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/json_text.h"

namespace vf {
namespace {

using Json = nlohmann::json;

// D65 white in XYZ and the CIE constants, as VTK's vtkMath uses them.
constexpr glm::dvec3 kWhiteXyz{0.9505, 1.000, 1.089};
constexpr double kLabEpsilon = 0.008856;
constexpr double kLabKappa = 7.787;

double srgbToLinear(double c) {
  return c > 0.04045 ? std::pow((c + 0.055) / 1.055, 2.4) : c / 12.92;
}

double linearToSrgb(double c) {
  return c > 0.0031308 ? 1.055 * std::pow(c, 1.0 / 2.4) - 0.055 : 12.92 * c;
}

double labForward(double t) {
  return t > kLabEpsilon ? std::cbrt(t) : kLabKappa * t + 16.0 / 116.0;
}

double labInverse(double f) {
  const double cube = f * f * f;
  return cube > kLabEpsilon ? cube : (f - 16.0 / 116.0) / kLabKappa;
}

// Moreland's Msh: the polar form of Lab (magnitude, saturation angle, hue angle).
glm::dvec3 labToMsh(const glm::dvec3& lab) {
  const double m = glm::length(lab);
  const double s = m > 0.001 ? std::acos(lab.x / m) : 0.0;
  const double h = s > 0.001 ? std::atan2(lab.z, lab.y) : 0.0;
  return {m, s, h};
}

glm::dvec3 mshToLab(const glm::dvec3& msh) {
  return {msh.x * std::cos(msh.y), msh.x * std::sin(msh.y) * std::cos(msh.z),
          msh.x * std::sin(msh.y) * std::sin(msh.z)};
}

// a1 - a2 the short way round, in [-pi, pi]. (VTK folds a positive difference beyond pi to its
// complement without changing the sign, so that where hue crosses +-pi, as viridis does between
// teal and green, it turns the long way and jumps at the next point; that is a defect, not the
// design, so the short way is taken on both sides here.)
double signedAngleDifference(double a1, double a2) {
  constexpr double kTurn = 2.0 * std::numbers::pi;
  double d = std::fmod(a1 - a2, kTurn);
  if (d > std::numbers::pi) d -= kTurn;
  if (d < -std::numbers::pi) d += kTurn;
  return d;
}

// The hue to give an unsaturated end (magnitude unsaturatedM) when interpolating from the
// saturated colour msh: spun so that the perceived change stays close to constant.
double adjustedHue(const glm::dvec3& msh, double unsaturatedM) {
  if (msh.x >= unsaturatedM - 0.1) return msh.z;
  const double spin =
      msh.y * std::sqrt(unsaturatedM * unsaturatedM - msh.x * msh.x) / (msh.x * std::sin(msh.y));
  return msh.z > -0.3 * std::numbers::pi ? msh.z + spin : msh.z - spin;
}

glm::dvec3 clamp01(const glm::dvec3& c) {
  return glm::clamp(c, glm::dvec3(0.0), glm::dvec3(1.0));
}

glm::dvec3 interpolate(ColorSpace space, double s, const glm::dvec3& a, const glm::dvec3& b) {
  switch (space) {
    case ColorSpace::Rgb:
      return clamp01((1.0 - s) * a + s * b);
    case ColorSpace::Lab:
      return labToRgb((1.0 - s) * rgbToLab(a) + s * rgbToLab(b));
    case ColorSpace::Diverging:
      return interpolateDiverging(s, a, b);
  }
  return a;
}

// vtkPiecewiseFunction's segment shape: the midpoint moves where the value is halfway, the
// sharpness bends the linear segment towards a step through a Hermite curve.
double shapedOpacity(const OpacityMapPoint& a, const OpacityMapPoint& b, double fraction) {
  const double midpoint = std::clamp(a.midpoint, 1e-5, 1.0 - 1e-5);
  double s = fraction < midpoint ? 0.5 * fraction / midpoint
                                 : 0.5 + 0.5 * (fraction - midpoint) / (1.0 - midpoint);
  if (a.sharpness > 0.99) return s < 0.5 ? a.opacity : b.opacity;
  if (a.sharpness < 0.01) return (1.0 - s) * a.opacity + s * b.opacity;
  const double power = 1.0 + 10.0 * a.sharpness;
  if (s < 0.5) {
    s = 0.5 * std::pow(2.0 * s, power);
  } else if (s > 0.5) {
    s = 1.0 - 0.5 * std::pow(2.0 * (1.0 - s), power);
  }
  const double ss = s * s;
  const double sss = ss * s;
  const double h1 = 2 * sss - 3 * ss + 1;
  const double h2 = -2 * sss + 3 * ss;
  const double h3 = sss - 2 * ss + s;
  const double h4 = sss - ss;
  const double tangent = (1.0 - a.sharpness) * (b.opacity - a.opacity);
  const double value = h1 * a.opacity + h2 * b.opacity + (h3 + h4) * tangent;
  return std::clamp(value, std::min(a.opacity, b.opacity), std::max(a.opacity, b.opacity));
}

// Index of the segment [i - 1, i] holding x strictly inside the points' range (right-continuous
// at a jump: equal x values resolve to the later point).
template <class Point>
std::size_t segmentEnd(const std::vector<Point>& points, double x) {
  const auto upper = std::upper_bound(points.begin(), points.end(), x,
                                      [](double v, const Point& p) { return v < p.x; });
  return static_cast<std::size_t>(upper - points.begin());
}

// Appends (x, value) to the nodes; an x not beyond the last node's (a jump in the map) moves just
// past it, since a TransferFunction needs strictly increasing scalars.
template <class Node, class Value>
void appendNode(std::vector<Node>& nodes, double x, const Value& value, double jumpWidth) {
  if (!nodes.empty() && !(x > nodes.back().scalar)) x = nodes.back().scalar + jumpWidth;
  nodes.push_back(Node{x, value});
}

double maxDifference(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = glm::abs(a - b);
  return std::max({d.x, d.y, d.z});
}
double maxDifference(double a, double b) {
  return std::abs(a - b);
}

// Samples f over [0, 1] into nodes at data positions x0 + t (x1 - x0), bisecting until the
// linear interpolation between neighbouring samples is within tolerance of f at the quarter
// points. The start is appended; the end is not (the next segment or the caller adds it).
template <class Node, class Value>
void sampleSegment(const std::function<Value(double)>& f, double x0, double x1, double tolerance,
                   std::vector<Node>& nodes, double jumpWidth) {
  constexpr int kMaxDepth = 14;
  const std::function<void(double, const Value&, double, const Value&, int)> bisect =
      [&](double t0, const Value& v0, double t1, const Value& v1, int depth) {
        bool close = depth >= kMaxDepth;
        const double tm = 0.5 * (t0 + t1);
        const Value vm = f(tm);
        if (!close) {
          close = true;
          for (double q : {0.25, 0.5, 0.75}) {
            const double t = t0 + q * (t1 - t0);
            const Value linear = v0 + q * (v1 - v0);
            if (maxDifference(q == 0.5 ? vm : f(t), linear) > tolerance) close = false;
          }
        }
        if (close) return;
        bisect(t0, v0, tm, vm, depth + 1);
        appendNode(nodes, x0 + tm * (x1 - x0), vm, jumpWidth);
        bisect(tm, vm, t1, v1, depth + 1);
      };
  const Value start = f(0.0);
  appendNode(nodes, x0, start, jumpWidth);
  bisect(0.0, start, 1.0, f(1.0), 0);
}

// The linear map from a function's own range onto [lo, hi].
struct RangeMap {
  double from0, from1, to0, to1;
  double operator()(double x) const {
    return from1 > from0 ? to0 + (x - from0) / (from1 - from0) * (to1 - to0) : to0;
  }
};

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

class PresetParser {
 public:
  explicit PresetParser(std::string source) : source_(std::move(source)) {}

  ColorMap parse(const Json& root, const std::string& name) const {
    if (root.is_object()) return preset(root, "");
    if (!root.is_array()) {
      throw DataError(source_ + ": expected a ParaView preset (an object or an array of them)");
    }
    std::vector<std::string> names;
    for (std::size_t i = 0; i < root.size(); ++i) {
      const std::string key = "[" + std::to_string(i) + "]";
      if (!root[i].is_object()) bad(key, "expected a preset object");
      names.push_back(root[i].contains("Name") && root[i]["Name"].is_string()
                          ? root[i]["Name"].get<std::string>()
                          : "");
      if (!name.empty() && names.back() == name) return preset(root[i], key);
    }
    if (name.empty() && root.size() == 1) return preset(root[0], "[0]");
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
    if (root.empty()) throw DataError(source_ + ": the file holds no preset");
    if (name.empty()) {
      throw DataError(source_ + ": holds " + std::to_string(root.size()) + " presets; name one (" +
                      list + ")");
    }
    throw DataError(source_ + ": no preset named '" + name + "' (have: " + list + ")");
  }

 private:
  [[noreturn]] void bad(const std::string& key, const std::string& message) const {
    throwAtKey(source_, key, message);
  }

  static std::string join(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
  }

  std::vector<double> flatNumbers(const Json& j, const std::string& key, std::size_t group) const {
    if (!j.is_array() || j.empty() || j.size() % group != 0) {
      bad(key, "expected a flat array of " + std::to_string(group) + "-number groups");
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (!j[i].is_number()) bad(key + "[" + std::to_string(i) + "]", "expected a number");
      out.push_back(j[i].get<double>());
      if (!std::isfinite(out.back())) {
        bad(key + "[" + std::to_string(i) + "]", "values must be finite");
      }
    }
    return out;
  }

  ColorMap preset(const Json& j, const std::string& at) const {
    ColorMap map;
    if (j.contains("Name")) {
      if (!j["Name"].is_string()) bad(join(at, "Name"), "expected a string");
      map.name = j["Name"].get<std::string>();
    }
    if (j.contains("ColorSpace")) {
      const Json& space = j["ColorSpace"];
      if (!space.is_string()) bad(join(at, "ColorSpace"), "expected a string");
      const std::string text = lower(space.get<std::string>());
      if (text == "rgb") {
        map.space = ColorSpace::Rgb;
      } else if (text == "lab" || text == "cielab") {
        map.space = ColorSpace::Lab;
      } else if (text == "diverging") {
        map.space = ColorSpace::Diverging;
      } else {
        bad(join(at, "ColorSpace"),
            "'" + space.get<std::string>() + "' is not supported (RGB, Lab or Diverging)");
      }
    }
    const std::string rgbKey = join(at, "RGBPoints");
    if (!j.contains("RGBPoints")) {
      bad(rgbKey, j.contains("IndexedColors")
                      ? "missing (categorical presets of IndexedColors are not supported)"
                      : "missing");
    }
    const std::vector<double> rgb = flatNumbers(j["RGBPoints"], rgbKey, 4);
    for (std::size_t i = 0; i < rgb.size(); i += 4) {
      const std::string key = rgbKey + "[" + std::to_string(i) + "]";
      if (!map.color.empty() && rgb[i] < map.color.back().x) {
        bad(key, "values must not decrease");
      }
      const glm::dvec3 c{rgb[i + 1], rgb[i + 2], rgb[i + 3]};
      if (glm::any(glm::lessThan(c, glm::dvec3(0.0))) ||
          glm::any(glm::greaterThan(c, glm::dvec3(1.0)))) {
        bad(key, "colour components must lie in [0, 1]");
      }
      map.color.push_back({rgb[i], c});
    }
    if (j.contains("Points")) {
      const std::string key0 = join(at, "Points");
      const std::vector<double> points = flatNumbers(j["Points"], key0, 4);
      for (std::size_t i = 0; i < points.size(); i += 4) {
        const std::string key = key0 + "[" + std::to_string(i) + "]";
        if (!map.opacity.empty() && points[i] < map.opacity.back().x) {
          bad(key, "values must not decrease");
        }
        if (points[i + 1] < 0.0) bad(key, "negative opacity");
        if (points[i + 2] < 0.0 || points[i + 2] > 1.0) bad(key, "midpoint must lie in [0, 1]");
        if (points[i + 3] < 0.0 || points[i + 3] > 1.0) bad(key, "sharpness must lie in [0, 1]");
        map.opacity.push_back({points[i], points[i + 1], points[i + 2], points[i + 3]});
      }
    }
    return map;
  }

  std::string source_;
};

}  // namespace

glm::dvec3 rgbToLab(const glm::dvec3& rgb) {
  const glm::dvec3 linear{srgbToLinear(rgb.r), srgbToLinear(rgb.g), srgbToLinear(rgb.b)};
  const glm::dvec3 xyz{0.4124 * linear.r + 0.3576 * linear.g + 0.1805 * linear.b,
                       0.2126 * linear.r + 0.7152 * linear.g + 0.0722 * linear.b,
                       0.0193 * linear.r + 0.1192 * linear.g + 0.9505 * linear.b};
  const glm::dvec3 f{labForward(xyz.x / kWhiteXyz.x), labForward(xyz.y / kWhiteXyz.y),
                     labForward(xyz.z / kWhiteXyz.z)};
  return {116.0 * f.y - 16.0, 500.0 * (f.x - f.y), 200.0 * (f.y - f.z)};
}

glm::dvec3 labToRgb(const glm::dvec3& lab) {
  const double fy = (lab.x + 16.0) / 116.0;
  const double fx = lab.y / 500.0 + fy;
  const double fz = fy - lab.z / 200.0;
  const glm::dvec3 xyz = kWhiteXyz * glm::dvec3(labInverse(fx), labInverse(fy), labInverse(fz));
  glm::dvec3 rgb{linearToSrgb(3.2406 * xyz.x - 1.5372 * xyz.y - 0.4986 * xyz.z),
                 linearToSrgb(-0.9689 * xyz.x + 1.8758 * xyz.y + 0.0415 * xyz.z),
                 linearToSrgb(0.0557 * xyz.x - 0.2040 * xyz.y + 1.0570 * xyz.z)};
  // Out of gamut: scale down the brightest channel to 1 (VTK's clip), then drop negatives.
  const double brightest = std::max({rgb.r, rgb.g, rgb.b});
  if (brightest > 1.0) rgb /= brightest;
  return glm::max(rgb, glm::dvec3(0.0));
}

glm::dvec3 interpolateDiverging(double s, const glm::dvec3& rgb1, const glm::dvec3& rgb2) {
  glm::dvec3 msh1 = labToMsh(rgbToLab(rgb1));
  glm::dvec3 msh2 = labToMsh(rgbToLab(rgb2));
  // Two distinct saturated ends: white goes in between, and each half interpolates to it.
  if (msh1.y > 0.05 && msh2.y > 0.05 &&
      std::abs(signedAngleDifference(msh1.z, msh2.z)) > 0.33 * std::numbers::pi) {
    const double whiteM = std::max({msh1.x, msh2.x, 88.0});
    if (s < 0.5) {
      msh2 = {whiteM, 0.0, 0.0};
      s = 2.0 * s;
    } else {
      msh1 = {whiteM, 0.0, 0.0};
      s = 2.0 * s - 1.0;
    }
  }
  // An unsaturated end has no meaningful hue: take one that suits the saturated end.
  if (msh1.y < 0.05 && msh2.y > 0.05) {
    msh1.z = adjustedHue(msh2, msh1.x);
  } else if (msh2.y < 0.05 && msh1.y > 0.05) {
    msh2.z = adjustedHue(msh1, msh2.x);
  }
  const glm::dvec3 msh{(1.0 - s) * msh1.x + s * msh2.x, (1.0 - s) * msh1.y + s * msh2.y,
                       msh1.z + s * signedAngleDifference(msh2.z, msh1.z)};
  return labToRgb(mshToLab(msh));
}

glm::dvec3 ColorMap::colorAt(double x) const {
  if (x <= color.front().x) return color.front().rgb;
  if (x >= color.back().x) return color.back().rgb;
  const std::size_t i = segmentEnd(color, x);
  const ColorMapPoint& a = color[i - 1];
  const ColorMapPoint& b = color[i];
  return interpolate(space, (x - a.x) / (b.x - a.x), a.rgb, b.rgb);
}

double ColorMap::opacityAt(double x) const {
  if (x <= opacity.front().x) return opacity.front().opacity;
  if (x >= opacity.back().x) return opacity.back().opacity;
  const std::size_t i = segmentEnd(opacity, x);
  const OpacityMapPoint& a = opacity[i - 1];
  const OpacityMapPoint& b = opacity[i];
  return shapedOpacity(a, b, (x - a.x) / (b.x - a.x));
}

std::vector<ColorNode> ColorMap::colorNodes(double lo, double hi, double tolerance) const {
  if (!(hi > lo)) hi = lo + 1.0;
  const RangeMap toData{color.front().x, color.back().x, lo, hi};
  const double jumpWidth = 1e-9 * (hi - lo);
  std::vector<ColorNode> nodes;
  for (std::size_t i = 1; i < color.size(); ++i) {
    const ColorMapPoint& a = color[i - 1];
    const ColorMapPoint& b = color[i];
    if (!(b.x > a.x)) continue;
    if (space == ColorSpace::Rgb) {
      appendNode(nodes, toData(a.x), a.rgb, jumpWidth);
      continue;
    }
    const std::function<glm::dvec3(double)> f = [&](double s) {
      return interpolate(space, s, a.rgb, b.rgb);
    };
    sampleSegment<ColorNode, glm::dvec3>(f, toData(a.x), toData(b.x), tolerance, nodes, jumpWidth);
  }
  appendNode(nodes, toData(color.back().x), color.back().rgb, jumpWidth);
  if (nodes.size() == 1) nodes.push_back({hi, nodes.front().rgb});
  return nodes;
}

std::vector<OpacityNode> ColorMap::opacityNodes(double lo, double hi, double tolerance) const {
  if (opacity.empty()) throw DataError(name + ": the preset has no opacity points");
  if (!(hi > lo)) hi = lo + 1.0;
  const RangeMap toData{opacity.front().x, opacity.back().x, lo, hi};
  const double jumpWidth = 1e-9 * (hi - lo);
  std::vector<OpacityNode> nodes;
  for (std::size_t i = 1; i < opacity.size(); ++i) {
    const OpacityMapPoint& a = opacity[i - 1];
    const OpacityMapPoint& b = opacity[i];
    if (!(b.x > a.x)) continue;
    const double x0 = toData(a.x);
    const double x1 = toData(b.x);
    if (a.sharpness > 0.99) {
      // A step at the midpoint: flat, then flat at the next value.
      const double step = x0 + std::clamp(a.midpoint, 1e-5, 1.0 - 1e-5) * (x1 - x0);
      appendNode(nodes, x0, a.opacity, jumpWidth);
      appendNode(nodes, step, a.opacity, jumpWidth);
      appendNode(nodes, step, b.opacity, jumpWidth);
      continue;
    }
    if (a.sharpness < 0.01 && a.midpoint == 0.5) {
      appendNode(nodes, x0, a.opacity, jumpWidth);
      continue;
    }
    const std::function<double(double)> f = [&](double s) { return shapedOpacity(a, b, s); };
    sampleSegment<OpacityNode, double>(f, x0, x1, tolerance, nodes, jumpWidth);
  }
  appendNode(nodes, toData(opacity.back().x), opacity.back().opacity, jumpWidth);
  if (nodes.size() == 1) nodes.push_back({hi, nodes.front().opacity});
  return nodes;
}

ColorMap parseColorMapText(std::string_view json, const std::string& sourceName,
                           const std::string& name) {
  const Json root = parseJsonText(json, sourceName, /*allowComments=*/true);
  return PresetParser(sourceName).parse(root, name);
}

ColorMap readColorMapFile(const std::filesystem::path& path, const std::string& name) {
  return parseColorMapText(readJsonFileText(path, "colour map"), path.string(), name);
}

}  // namespace vf
