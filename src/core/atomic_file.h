// Atomic output files: written under a temporary name in the same folder, then renamed into place.
#pragma once

#include <string>
#include <vector>

namespace pvsim {

/// Writes `content` to `path` so that `path` is either absent, its old self, or complete.
/// @throws InputError naming `field` when the folder is missing or not writable.
void WriteFileAtomically(const std::string& path, const std::string& content,
                         const std::string& field);

/// One file of WriteFilesAtomically.
struct OutputFile {
  std::string path;
  std::string content;
  std::string field;  // named in the errors about this file
};

/// Writes each file as WriteFileAtomically does, but every folder is checked and every file
/// written under its temporary name before the first is renamed into place: a failure leaves none
/// of them new.
void WriteFilesAtomically(const std::vector<OutputFile>& files);

}  // namespace pvsim
