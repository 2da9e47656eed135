#pragma once
// Scalar-to-colour maps for colouring point clouds (e.g. by distance to the true surface).

#include <span>
#include <vector>

#include "limo/sim/render/image.hpp"

namespace limo::sim::render {

enum class ColorMap { kViridis, kTurbo };

/// Colour of `t` in [0, 1] (clamped; NaN maps to magenta so it is never silently hidden).
Rgb8 colormap(ColorMap map, double t);

/// Colours `values` linearly between `vmin` (t = 0) and `vmax` (t = 1). Throws if vmax <= vmin.
std::vector<Rgb8> colorize(std::span<const float> values, float vmin, float vmax,
                           ColorMap map = ColorMap::kViridis);

}  // namespace limo::sim::render
