// Atomic output files: written under a temporary name in the same folder, then renamed into place.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace pvsim::episode {

/// Writes `content` to `path` so that `path` is either absent, its old self, or complete.
/// @throws InputError naming `field` when the folder is missing or not writable.
void WriteFileAtomically(const std::string& path, const std::string& content,
                         const std::string& field);

/// Writes an image (format from the extension: .png, .exr, ...) atomically, as WriteFileAtomically.
void WriteImageAtomically(const std::string& path, const cv::Mat& image, const std::string& field);

}  // namespace pvsim::episode
