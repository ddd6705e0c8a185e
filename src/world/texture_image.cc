// PNG through libpng with the transforms OpenCV's PNG decoder applies for IMREAD_COLOR (so the
// pixels are OpenCV's), but with an error handler that keeps the message instead of printing it.
#include "world/texture_image.h"

#include <png.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <csetjmp>
#include <cstdio>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <utility>
#include <vector>

#include "core/errors.h"

namespace pvsim::world {
namespace {

bool IsPng(const std::string& bytes) {
  return bytes.size() >= 24 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

// Width and height from a PNG's IHDR or a JPEG's frame header, or nothing for other bytes.
std::optional<std::pair<std::uint32_t, std::uint32_t>> ImageHeaderSize(const std::string& bytes) {
  const auto byte = [&bytes](std::size_t i) {
    return static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i]));
  };
  const auto big_endian = [&byte](std::size_t i, int count) {
    std::uint32_t value = 0;
    for (int k = 0; k < count; ++k) value = value << 8 | byte(i + static_cast<std::size_t>(k));
    return value;
  };
  if (IsPng(bytes)) return std::make_pair(big_endian(16, 4), big_endian(20, 4));
  if (bytes.size() < 4 || byte(0) != 0xFF || byte(1) != 0xD8) return std::nullopt;
  for (std::size_t at = 2; at + 9 < bytes.size() && byte(at) == 0xFF;) {
    const std::uint32_t marker = byte(at + 1);
    const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                       marker != 0xCC;
    if (frame) return std::make_pair(big_endian(at + 7, 2), big_endian(at + 5, 2));
    at += 2 + big_endian(at + 2, 2);
  }
  return std::nullopt;
}

// Whether a JPEG's end-of-image marker follows its first scan. The scans cannot hold FF D9 (an FF
// byte there is followed by 00 or a restart marker), so its absence means the file was cut short;
// OpenCV then decodes what is there and fills the rest with grey, silently.
bool JpegHasItsEnd(const std::string& bytes) {
  const auto byte = [&bytes](std::size_t i) { return static_cast<unsigned char>(bytes[i]); };
  for (std::size_t at = 2; at + 3 < bytes.size() && byte(at) == 0xFF;) {
    if (byte(at + 1) == 0xDA) return bytes.find("\xFF\xD9", at + 2) != std::string::npos;
    at += 2 + (std::size_t{byte(at + 2)} << 8 | byte(at + 3));
  }
  return false;
}

// What libpng's callbacks share: the file's bytes, where reading stands, and the first error.
struct PngReading {
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t at = 0;
  char message[200] = {};
  std::jmp_buf jump = {};
};

void ReadPngBytes(png_structp png, png_bytep out, png_size_t count) {
  auto* reading = static_cast<PngReading*>(png_get_io_ptr(png));
  if (count > reading->size - reading->at) png_error(png, "the file ends inside the image");
  std::memcpy(out, reading->data + reading->at, count);
  reading->at += count;
}

[[noreturn]] void KeepPngError(png_structp png, png_const_charp message) {
  auto* reading = static_cast<PngReading*>(png_get_error_ptr(png));
  std::snprintf(reading->message, sizeof reading->message, "%s", message);
  std::longjmp(reading->jump, 1);
}

void IgnorePngWarning(png_structp /*png*/, png_const_charp /*message*/) {}

// Decodes the PNG of `reading` into `rows` (height rows of 3 * width bytes, sized from the header)
// as OpenCV's decoder does for IMREAD_COLOR, without its BGR order. False with reading.message set
// on any libpng error. Only plain data lives across the setjmp.
bool DecodePng(PngReading& reading, png_bytepp rows, std::uint32_t width, std::uint32_t height) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &reading, KeepPngError,
                                           IgnorePngWarning);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return false;
  }
  if (setjmp(reading.jump) != 0) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &reading, ReadPngBytes);
  png_read_info(png, info);
  if (png_get_image_width(png, info) != width || png_get_image_height(png, info) != height) {
    png_error(png, "the header's size changed");
  }
  const int color = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (depth == 16) png_set_strip_16(png);
  png_set_strip_alpha(png);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((color & PNG_COLOR_MASK_COLOR) == 0 && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if ((color & PNG_COLOR_MASK_COLOR) == 0) png_set_gray_to_rgb(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != 3 * static_cast<std::size_t>(width)) {
    png_error(png, "unexpected row size after expansion to 8-bit RGB");
  }
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

}  // namespace

cv::Mat ReadTextureImage(const std::string& image_path, const std::string& spec_file) {
  const auto fail = [&](const std::string& problem) {
    throw InputError(spec_file, "target.texture", problem);
  };
  if (!std::filesystem::is_regular_file(image_path)) fail("file not found: " + image_path);
  std::ifstream in(image_path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto size = ImageHeaderSize(bytes);
  if (!size) fail("not a PNG or JPEG image: " + image_path);
  const auto [width, height] = *size;
  if (width > kMaxTexturePixels || height > kMaxTexturePixels) {
    fail(image_path + " is " + std::to_string(width) + "x" + std::to_string(height) +
         " px, at most " + std::to_string(kMaxTexturePixels) + " on each side");
  }
  if (width == 0 || height == 0) fail(image_path + " has no pixels");
  if (IsPng(bytes)) {
    cv::Mat rgb(static_cast<int>(height), static_cast<int>(width), CV_8UC3);
    std::vector<png_bytep> rows(height);
    for (std::uint32_t row = 0; row < height; ++row) rows[row] = rgb.ptr(static_cast<int>(row));
    PngReading reading;
    reading.data = reinterpret_cast<const unsigned char*>(bytes.data());
    reading.size = bytes.size();
    if (!DecodePng(reading, rows.data(), width, height)) {
      fail("not a readable PNG: " + image_path + " (" +
           (reading.message[0] != 0 ? reading.message : "out of memory") + ")");
    }
    return rgb;
  }
  if (!JpegHasItsEnd(bytes)) {
    fail("not a readable JPEG: " + image_path + " (the file ends before the image's end marker)");
  }
  cv::Mat image;
  try {
    image = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U,
                                 const_cast<char*>(bytes.data())),
                         cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
    image.release();  // OpenCV's assertion text is no message for the user
  }
  if (image.empty()) fail("not a readable image: " + image_path);
  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

}  // namespace pvsim::world
