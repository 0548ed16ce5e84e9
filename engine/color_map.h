#pragma once
// Colour maps as ParaView defines them: its preset JSON ("Export" in the colour map editor) and a
// few of its standard presets by name. A map is evaluated the way vtkColorTransferFunction and
// vtkPiecewiseFunction evaluate theirs (interpolation in the preset's colour space; opacity with
// midpoint and sharpness), and turned into the piecewise-linear RGB nodes a TransferFunction holds
// by sampling it finely enough that the nodes follow the map within a tolerance.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/transfer_function.h"

namespace vf {

enum class ColorSpace { Rgb, Lab, Diverging };

struct ColorMapPoint {
  double x;
  glm::dvec3 rgb;
};

// A point of ParaView's "Points" (the opacity function): value, opacity, and the shape of the
// segment to the next point (midpoint in (0, 1), sharpness in [0, 1]; 0.5 and 0 are linear).
struct OpacityMapPoint {
  double x;
  double opacity;
  double midpoint = 0.5;
  double sharpness = 0.0;
};

struct ColorMap {
  std::string name;
  ColorSpace space = ColorSpace::Rgb;
  std::vector<ColorMapPoint> color;      // sorted by x; equal x marks a jump
  std::vector<OpacityMapPoint> opacity;  // sorted by x; empty when the preset has none

  // The colour at x in the map's own units (clamped to its end points).
  glm::dvec3 colorAt(double x) const;
  // The opacity at x in the map's own units (clamped); requires opacity points.
  double opacityAt(double x) const;

  // Piecewise-linear RGB nodes over [lo, hi] that follow colorAt (the map's range stretched onto
  // [lo, hi], as ParaView's "rescale to data range") within `tolerance` per channel.
  std::vector<ColorNode> colorNodes(double lo, double hi, double tolerance = 1.0 / 1024) const;
  // The same for the opacity points (each function stretched from its own range).
  std::vector<OpacityNode> opacityNodes(double lo, double hi, double tolerance = 1.0 / 1024) const;
};

// ParaView preset JSON: one preset object, or an array of them (ParaView's export). `name` picks
// one by its "Name" when the text holds several; empty takes the only one. Throws DataError naming
// the source and the key.
ColorMap parseColorMapText(std::string_view json, const std::string& sourceName,
                           const std::string& name = "");
ColorMap readColorMapFile(const std::filesystem::path& path, const std::string& name = "");

// ParaView's standard presets by name ("Cool to Warm", "Viridis (matplotlib)", ...); throws
// DataError listing the names for an unknown one.
ColorMap builtInColorMap(const std::string& name);
std::vector<std::string> builtInColorMapNames();

// Colour space conversions as VTK does them (sRGB with its gamma, D65 white point).
glm::dvec3 rgbToLab(const glm::dvec3& rgb);
glm::dvec3 labToRgb(const glm::dvec3& lab);
// Moreland's diverging interpolation between two RGB colours (s in [0, 1]).
glm::dvec3 interpolateDiverging(double s, const glm::dvec3& rgb1, const glm::dvec3& rgb2);

}  // namespace vf
