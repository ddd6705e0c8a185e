// Image encoding by extension; OpenEXR is switched on here, as OpenCV keeps it off by default.
#include "outputs/image_encoding.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "core/errors.h"

namespace pvsim::outputs {

std::string EncodeImage(const std::string& path, const cv::Mat& image, const std::string& field) {
  const std::string extension = std::filesystem::path(path).extension().string();
  if (extension == ".exr") ::setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  std::vector<unsigned char> bytes;
  bool encoded = false;
  try {
    encoded = !extension.empty() && cv::imencode(extension, image, bytes);
  } catch (const cv::Exception&) {
    encoded = false;
  }
  if (!encoded) {
    throw InputError(path, field, "cannot write an image with extension '" + extension + "'");
  }
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace pvsim::outputs
