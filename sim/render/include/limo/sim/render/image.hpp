#pragma once
// RGB8 images and PNG input/output (libpng).

#include <cstdint>
#include <filesystem>
#include <vector>

namespace limo::sim::render {

/// 8-bit RGB colour.
struct Rgb8 {
  std::uint8_t r = 0;  ///< red, 0..255
  std::uint8_t g = 0;  ///< green, 0..255
  std::uint8_t b = 0;  ///< blue, 0..255
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};

/// An RGB8 image, rows stored top-down, 3 bytes per pixel.
struct Image {
  int width = 0;                  ///< pixels
  int height = 0;                 ///< pixels
  std::vector<std::uint8_t> rgb;  ///< width * height * 3 bytes, row 0 is the top row

  Image() = default;
  Image(int w, int h, Rgb8 fill = {});

  /// Pixel at column x (left to right) and row y (top to bottom). No bounds check.
  Rgb8 at(int x, int y) const;
  void set(int x, int y, Rgb8 c);
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  /// Number of distinct colours (stops counting at `limit`).
  int distinct_colors(int limit = 1 << 20) const;
};

/// Writes an 8-bit RGB PNG. Throws std::runtime_error naming the path on failure.
void save_png(const std::filesystem::path& path, const Image& image);

/// Reads a PNG (any bit depth / colour type) as RGB8. Throws std::runtime_error naming the path.
Image load_png(const std::filesystem::path& path);

}  // namespace limo::sim::render
