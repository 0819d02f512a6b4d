#include "examples/stereo/png_io.h"

#include <png.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace ceres_asker {
namespace stereo {
namespace {

// Larger images than this (in pixels) are refused rather than allocated.
constexpr uint64_t kMaxPixels = uint64_t{1} << 28;

bool Fail(const std::string& path, const std::string& what, std::string* error) {
  if (error != nullptr) *error = path + ": " + what;
  return false;
}

}  // namespace

bool ReadPng(const std::string& path, Image* image, std::string* error,
             int channels) {
  if (image == nullptr) return Fail(path, "no output image given", error);
  if (channels != 0 && channels != 1 && channels != 3) {
    return Fail(path, "channels must be 0, 1 or 3, got " + std::to_string(channels),
                error);
  }
  // Opening the file ourselves gives a clearer message than libpng's.
  FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    return Fail(path, std::string("cannot open: ") + std::strerror(errno), error);
  }
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_stdio(&png, file)) {
    const std::string message = png.message;
    png_image_free(&png);
    std::fclose(file);
    return Fail(path, "not a readable PNG file (" + message + ")", error);
  }
  if (png.width == 0 || png.height == 0 ||
      static_cast<uint64_t>(png.width) * png.height > kMaxPixels) {
    png_image_free(&png);
    std::fclose(file);
    return Fail(path, "unsupported dimensions " + std::to_string(png.width) + "x" +
                          std::to_string(png.height), error);
  }
  if (channels == 0) {
    channels = (png.format & PNG_FORMAT_FLAG_COLOR) ? 3 : 1;
  }
  png.format = channels == 3 ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  Image out;
  out.width = static_cast<int>(png.width);
  out.height = static_cast<int>(png.height);
  out.channels = channels;
  out.pixels.assign(PNG_IMAGE_SIZE(png), 0);
  const png_int_32 stride = static_cast<png_int_32>(PNG_IMAGE_ROW_STRIDE(png));
  const bool ok = png_image_finish_read(&png, /*background=*/nullptr,
                                        out.pixels.data(), stride,
                                        /*colormap=*/nullptr) != 0;
  const std::string message = png.message;
  png_image_free(&png);
  std::fclose(file);
  if (!ok) return Fail(path, "corrupt or truncated PNG data (" + message + ")", error);
  *image = std::move(out);
  return true;
}

bool WritePng(const std::string& path, const Image& image, std::string* error) {
  if (image.channels != 1 && image.channels != 3) {
    return Fail(path, "can only write gray or RGB images, got " +
                          std::to_string(image.channels) + " channels", error);
  }
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<size_t>(image.width) * image.height *
                                 image.channels) {
    return Fail(path, "image size does not match its pixel buffer", error);
  }
  FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    return Fail(path, std::string("cannot create: ") + std::strerror(errno), error);
  }
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = image.channels == 3 ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  const bool ok = png_image_write_to_stdio(&png, file, /*convert_to_8bit=*/0,
                                           image.pixels.data(),
                                           image.width * image.channels,
                                           /*colormap=*/nullptr) != 0;
  const std::string message = png.message;
  png_image_free(&png);
  const bool closed = std::fclose(file) == 0;
  if (!ok) return Fail(path, "cannot write PNG (" + message + ")", error);
  if (!closed) return Fail(path, std::string("cannot write: ") + std::strerror(errno), error);
  return true;
}

Image ToGray(const Image& image) {
  if (image.channels < 3) return image;
  Image gray(image.width, image.height, 1);
  const size_t n = static_cast<size_t>(image.width) * image.height;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = image.pixels.data() + i * image.channels;
    gray.pixels[i] = static_cast<uint8_t>((77 * p[0] + 150 * p[1] + 29 * p[2] + 128) >> 8);
  }
  return gray;
}

}  // namespace stereo
}  // namespace ceres_asker
