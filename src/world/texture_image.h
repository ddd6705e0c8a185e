// Reading a target texture from a PNG or JPEG file, with every problem one InputError.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace pvsim::world {

/// At most this many pixels on each side: 192 MiB decoded.
inline constexpr std::uint32_t kMaxTexturePixels = 8192;

/// The 8-bit RGB pixels of the PNG or JPEG file `image_path`. Its size is read from its header
/// before it is decoded (a PNG of 875 kB may claim 30000 x 30000 pixels, 2.7 GB decoded); a PNG is
/// decoded by libpng with its messages kept for the error (libpng's own handler prints
/// "libpng error: ..." on stderr). Throws InputError(spec_file, "target.texture", ...).
cv::Mat ReadTextureImage(const std::string& image_path, const std::string& spec_file);

}  // namespace pvsim::world
