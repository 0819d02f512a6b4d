// Minimal PNG input and output for the stereo example, on libpng's
// simplified API (png_image). Every failure is returned as a message that
// names the file; nothing here aborts or longjmps into the caller.
#ifndef CERES_ASKER_EXAMPLES_STEREO_PNG_IO_H_
#define CERES_ASKER_EXAMPLES_STEREO_PNG_IO_H_

#include <cstdint>
#include <string>
#include <vector>

namespace ceres_asker {
namespace stereo {

// An 8-bit image, row-major, channels interleaved: pixel (x, y), channel c
// is pixels[(y * width + x) * channels + c]. channels is 1 (gray) or 3 (RGB).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<uint8_t> pixels;

  Image() = default;
  Image(int w, int h, int c, uint8_t fill = 0)
      : width(w), height(h), channels(c),
        pixels(static_cast<size_t>(w) * h * c, fill) {}

  bool empty() const { return pixels.empty(); }
  uint8_t& at(int x, int y, int c = 0) {
    return pixels[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  uint8_t at(int x, int y, int c = 0) const {
    return pixels[(static_cast<size_t>(y) * width + x) * channels + c];
  }
};

// Reads a PNG file of any type libpng knows (gray, gray+alpha, RGB, RGBA,
// palette, 1–16 bits) as 8-bit pixels.
//   channels = 0: gray for gray files, RGB for colour files (palette files
//                 count as colour: their palette may hold colours);
//   channels = 1: always gray (palettes are expanded, colour is converted
//                 by libpng; a palette mapping 0 → 0 and 1 → 255 gives 0/255);
//   channels = 3: always RGB.
// Alpha is dropped (composited onto black). Returns false with *error
// (if not null) naming the file on any failure: missing or unreadable file,
// not a PNG, truncated or corrupt data, absurd dimensions.
bool ReadPng(const std::string& path, Image* image, std::string* error,
             int channels = 0);

// Writes an 8-bit gray (channels 1) or RGB (channels 3) image.
bool WritePng(const std::string& path, const Image& image, std::string* error);

// ITU-R BT.601 luma, (77 R + 150 G + 29 B + 128) / 256; a gray image is
// returned unchanged.
Image ToGray(const Image& image);

}  // namespace stereo
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_STEREO_PNG_IO_H_
