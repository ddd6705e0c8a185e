// Temporary-name-then-rename writes, so an interrupted run never leaves a file that looks whole.
#include "core/atomic_file.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/errors.h"

namespace pvsim {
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

}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& content,
                         const std::string& field) {
  WriteFilesAtomically({OutputFile{path, content, field}});
}

void WriteFilesAtomically(const std::vector<OutputFile>& files) {
  for (const OutputFile& file : files) CheckFolder(file.path, file.field);
  std::vector<std::string> temporaries;
  auto remove_temporaries = [&temporaries] {
    for (const std::string& temporary : temporaries) std::remove(temporary.c_str());
  };
  for (const OutputFile& file : files) {
    temporaries.push_back(TemporarySibling(file.path));
    std::ofstream out(temporaries.back(), std::ios::binary | std::ios::trunc);
    out << file.content;
    out.flush();
    if (!out) {
      remove_temporaries();
      throw InputError(file.path, file.field, "cannot write the file");
    }
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::error_code error;
    fs::rename(temporaries[i], files[i].path, error);
    if (error) {
      temporaries.erase(temporaries.begin(), temporaries.begin() + static_cast<std::ptrdiff_t>(i));
      remove_temporaries();
      throw InputError(files[i].path, files[i].field, "cannot write: " + error.message());
    }
  }
}

}  // namespace pvsim
