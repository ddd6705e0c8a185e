// Images encoded in the format their file name's extension asks for, for the atomic writes of core.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace pvsim::outputs {

/// `image` encoded in the format of `path`'s extension (.png, .exr, ...), for WriteFilesAtomically.
/// @throws InputError naming `field` when no format of that extension can hold the image.
std::string EncodeImage(const std::string& path, const cv::Mat& image, const std::string& field);

}  // namespace pvsim::outputs
