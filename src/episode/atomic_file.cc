// Temporary-name-then-rename writes, so an interrupted run never leaves a file that looks whole.
#include "episode/atomic_file.h"

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/errors.h"

namespace pvsim::episode {
namespace {

namespace fs = std::filesystem;

// A sibling of `path` that keeps its extension (OpenCV picks the format from it).
std::string TemporarySibling(const std::string& path) {
  const fs::path target(path);
  const fs::path name = "." + target.stem().string() + ".partial-" + std::to_string(::getpid()) +
                        target.extension().string();
  return (target.parent_path() / name).string();
}

void CheckFolder(const std::string& path, const std::string& field) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent)) {
    throw InputError(path, field, "folder " + parent.string() + " does not exist");
  }
}

void Publish(const std::string& temporary, const std::string& path, const std::string& field) {
  std::error_code error;
  fs::rename(temporary, path, error);
  if (error) {
    fs::remove(temporary, error);
    throw InputError(path, field, "cannot write: " + error.message());
  }
}

}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& content,
                         const std::string& field) {
  CheckFolder(path, field);
  const std::string temporary = TemporarySibling(path);
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << content;
    out.flush();
    if (!out) {
      std::remove(temporary.c_str());
      throw InputError(path, field, "cannot write the file");
    }
  }
  Publish(temporary, path, field);
}

void WriteImageAtomically(const std::string& path, const cv::Mat& image, const std::string& field) {
  CheckFolder(path, field);
  const std::string extension = fs::path(path).extension().string();
  if (extension == ".exr") ::setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  const std::string temporary = TemporarySibling(path);
  bool written = false;
  try {
    written = cv::imwrite(temporary, image);
  } catch (const cv::Exception& error) {
    written = false;
  }
  if (!written) {
    std::remove(temporary.c_str());
    throw InputError(path, field, "cannot write an image with extension '" + extension + "'");
  }
  Publish(temporary, path, field);
}

}  // namespace pvsim::episode
