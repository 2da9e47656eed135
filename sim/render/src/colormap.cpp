#include "limo/sim/render/colormap.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace limo::sim::render {
namespace {

using Anchor = std::array<double, 3>;

// Colours sampled at t = 0, 1/8, ..., 1 (values in 0..255); linear interpolation between.
constexpr std::array<Anchor, 9> kViridis{{{68, 1, 84},
                                          {71, 44, 122},
                                          {59, 82, 139},
                                          {44, 114, 142},
                                          {33, 145, 140},
                                          {39, 173, 129},
                                          {94, 201, 98},
                                          {170, 220, 50},
                                          {253, 231, 37}}};
constexpr std::array<Anchor, 9> kTurbo{{{48, 18, 59},
                                        {65, 105, 227},
                                        {39, 170, 246},
                                        {26, 229, 182},
                                        {114, 254, 94},
                                        {200, 239, 52},
                                        {254, 185, 56},
                                        {241, 94, 29},
                                        {122, 4, 3}}};

Rgb8 interpolate(const std::array<Anchor, 9>& table, double t) {
  const double s = std::clamp(t, 0.0, 1.0) * double(table.size() - 1);
  const auto i = std::min<std::size_t>(std::size_t(s), table.size() - 2);
  const double f = s - double(i);
  auto mix = [&](int c) {
    return std::uint8_t(std::lround((1.0 - f) * table[i][c] + f * table[i + 1][c]));
  };
  return {mix(0), mix(1), mix(2)};
}

}  // namespace

Rgb8 colormap(ColorMap map, double t) {
  if (std::isnan(t)) {
    return {255, 0, 255};
  }
  return interpolate(map == ColorMap::kViridis ? kViridis : kTurbo, t);
}

std::vector<Rgb8> colorize(std::span<const float> values, float vmin, float vmax, ColorMap map) {
  if (!(vmax > vmin)) {
    throw std::invalid_argument("colorize: vmax (" + std::to_string(vmax) +
                                ") must be greater than vmin (" + std::to_string(vmin) + ")");
  }
  std::vector<Rgb8> out;
  out.reserve(values.size());
  for (const float v : values) {
    out.push_back(colormap(map, (double(v) - vmin) / (double(vmax) - vmin)));
  }
  return out;
}

}  // namespace limo::sim::render
