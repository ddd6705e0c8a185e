// Test helpers for the CLI tests: running pvsim or a tool as a user would, and temporary run
// folders.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace pvsim::testing {

/// What a finished command printed and returned.
struct CommandOutput {
  int exit_code = -1;  // -1 when the command did not exit normally
  std::string out;     // stdout
  std::string err;     // stderr, without pvsim's one-time "pvsim: GL renderer: ..." line
};

/// The pvsim binary of this build.
inline std::string PvsimBinary() { return std::string(PVSIM_BINARY_DIR) + "/pvsim"; }

/// Runs `command` through the shell in the source tree and collects its exit code, stdout and
/// stderr.
inline CommandOutput RunCommand(const std::string& command) {
  static int counter = 0;
  const std::filesystem::path err_path =
      std::filesystem::temp_directory_path() /
      ("pvsim_cli_stderr_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  const std::string full =
      "cd '" + std::string(PVSIM_SOURCE_DIR) + "' && " + command + " 2>'" + err_path.string() + "'";
  CommandOutput result;
  FILE* pipe = ::popen(full.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  while (std::fgets(buffer.data(), buffer.size(), pipe)) result.out += buffer.data();
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream err_file(err_path);
  std::string line;
  while (std::getline(err_file, line)) {
    if (line.rfind("pvsim: GL renderer:", 0) != 0) result.err += line + "\n";
  }
  std::error_code ignored;
  std::filesystem::remove(err_path, ignored);
  return result;
}

/// The whole content of a file ("" when it cannot be read).
inline std::string ReadFileText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// How many lines `text` holds (its newline characters).
inline int LineCount(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

/// A fresh temporary folder, removed with its content at the end of the scope.
class TemporaryFolder {
 public:
  explicit TemporaryFolder(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              ("pvsim_" + name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TemporaryFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace pvsim::testing
