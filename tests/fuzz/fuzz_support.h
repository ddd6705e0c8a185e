// Shared pieces of the fuzz targets: splitting one input into files, a private scratch folder, and
// the check that a refusal is one line naming its file.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/errors.h"

namespace pvsim::fuzz {

/// The line that separates the parts of a multi-file input ("summary.json", then "log.csv", ...).
inline constexpr const char* kPartSeparator = "\n=====\n";

/// Splits `data` at the first `count - 1` separators into exactly `count` parts (missing ones are
/// empty), so that a seed reads as the files it stands for.
inline std::vector<std::string> SplitParts(const std::uint8_t* data, std::size_t size,
                                           std::size_t count) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> parts;
  std::size_t begin = 0;
  while (parts.size() + 1 < count) {
    const std::size_t found = text.find(kPartSeparator, begin);
    if (found == std::string::npos) break;
    parts.push_back(text.substr(begin, found - begin));
    begin = found + std::strlen(kPartSeparator);
  }
  parts.push_back(text.substr(begin));
  parts.resize(count);
  return parts;
}

/// A folder of this process's own under /dev/shm (or TMPDIR), emptied by Reset() before each
/// input and removed at exit.
class ScratchFolder {
 public:
  ScratchFolder() {
    const char* tmp = std::getenv("TMPDIR");
    const std::string base = std::filesystem::is_directory("/dev/shm") ? "/dev/shm"
                             : tmp                                     ? tmp
                                                                       : "/tmp";
    std::string pattern = base + "/pvsim-fuzz-XXXXXX";
    if (!mkdtemp(pattern.data())) {
      std::perror("pvsim fuzz: mkdtemp");
      std::abort();
    }
    root_ = pattern;
  }
  ~ScratchFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(root_, ignored);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;

  /// Removes everything inside the folder.
  void Reset() const {
    for (const auto& entry : std::filesystem::directory_iterator(root_)) {
      std::filesystem::remove_all(entry.path());
    }
  }

  /// Writes `text` to the folder-relative `name` (parent folders created) and returns its path.
  std::string Write(const std::string& name, const std::string& text) const {
    const std::filesystem::path path = root_ / name;
    std::filesystem::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
  }

  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path root_;
};

/// Aborts (a finding for libFuzzer, a failed replay test) unless `error` is the promised refusal:
/// one line of at most `max_bytes` whose file is one of `files`.
inline void CheckRefusal(const InputError& error, const std::vector<std::string>& files,
                         std::size_t max_bytes = 2048) {
  const std::string message = error.what();
  bool names_a_file = false;
  for (const std::string& file : files) names_a_file = names_a_file || error.file() == file;
  if (message.find_first_of("\n\r") != std::string::npos || message.size() > max_bytes ||
      !names_a_file) {
    std::fprintf(stderr, "pvsim fuzz: not a one-line refusal naming its file (%zu bytes): %s\n",
                 message.size(), message.c_str());
    std::abort();
  }
  // For curating a corpus: which inputs are refused, and why.
  if (std::getenv("PVSIM_FUZZ_VERBOSE")) std::printf("refused: %s\n", message.c_str());
}

/// Aborts with the exception's text: anything but an InputError from bad input is a defect.
[[noreturn]] inline void Unexpected(const char* target, const std::exception& error) {
  std::fprintf(stderr, "pvsim fuzz (%s): unexpected exception: %s\n", target, error.what());
  std::abort();
}

}  // namespace pvsim::fuzz
