// Writing and publishing run directories; the summary's JSON layout.
#include "outputs/run_directory.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/atomic_file.h"
#include "core/errors.h"

namespace pvsim::outputs {
namespace {

namespace fs = std::filesystem;

nlohmann::json PoseErrorJson(const episode::PoseErrorReport& error) {
  return {
      {"translation_mm",
       {error.translation_mm.x(), error.translation_mm.y(), error.translation_mm.z()}},
      {"rotation_deg", {error.rotation_deg.x(), error.rotation_deg.y(), error.rotation_deg.z()}},
      {"translation_norm_mm", error.translation_norm_mm},
      {"rotation_norm_deg", error.rotation_norm_deg}};
}

// Everything a run directory may hold: what pvsim run writes and the plots tools/plot_run.py adds.
// Any other entry is the user's, and replacing the folder would destroy it.
constexpr std::array<const char*, 7> kRunFiles = {
    "spec.yaml",    "log.csv",        "summary.json",     "video.mp4",
    "velocity.png", "pose_error.png", "feature_error.png"};
constexpr std::uintmax_t kMaxSummaryBytes = 1 << 20;

bool IsRunFile(const std::string& name) {
  return std::find(kRunFiles.begin(), kRunFiles.end(), name) != kRunFiles.end();
}

bool IsRunSummary(const fs::path& path) {
  std::error_code error;
  if (fs::file_size(path, error) > kMaxSummaryBytes || error) return false;
  std::ifstream in(path, std::ios::binary);
  const nlohmann::json summary = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  return summary.is_object() && summary.contains("version") && summary["version"].is_string() &&
         summary.contains("outcome") && summary["outcome"].is_string();
}

void CheckReplaceable(const std::string& out_dir) {
  std::error_code error;
  if (!fs::exists(fs::symlink_status(out_dir, error))) return;
  std::string why;
  if (!IsRunDirectory(out_dir, &why)) {
    throw InputError("command line", "--out",
                     out_dir + " " + why + "; pvsim run replaces only an earlier run directory");
  }
}

std::string StagingName(const std::string& name, pid_t pid) {
  return "." + name + ".partial-" + std::to_string(pid);
}

// The process that made a staging sibling `.NAME.partial-PID` (or its `.old`), or 0 if `entry` is
// not one.
pid_t StagingOwner(const std::string& entry, const std::string& name) {
  const std::string prefix = "." + name + ".partial-";
  if (entry.rfind(prefix, 0) != 0) return 0;
  std::string digits = entry.substr(prefix.size());
  if (digits.size() > 4 && digits.compare(digits.size() - 4, 4, ".old") == 0) {
    digits.resize(digits.size() - 4);
  }
  if (digits.empty() || digits.size() > 9 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return 0;
  }
  return static_cast<pid_t>(std::stol(digits));
}

// A run killed before it could clean up (kill -9, a crash) leaves its staging folder behind; the
// lock on NAME is held, so no live run of this name owns one unless its process still exists.
void RemoveStaleStaging(const fs::path& parent, const std::string& name) {
  std::error_code error;
  fs::directory_iterator entries(parent.empty() ? fs::path(".") : parent, error);
  if (error) return;
  std::vector<fs::path> stale;
  for (const fs::directory_entry& entry : entries) {
    const pid_t owner = StagingOwner(entry.path().filename().string(), name);
    if (owner > 0 && owner != ::getpid() && ::kill(owner, 0) != 0 && errno == ESRCH) {
      stale.push_back(entry.path());
    }
  }
  for (const fs::path& path : stale) fs::remove_all(path, error);
}

// An exclusive lock on `path` (created when missing), or -1 when another process holds it.
int LockExclusively(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw InputError("command line", "--out",
                     "cannot create " + path + ": " + std::strerror(errno));
  }
  struct stat opened {};
  struct stat named {};
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0 || ::fstat(fd, &opened) != 0 ||
      ::stat(path.c_str(), &named) != 0 || opened.st_ino != named.st_ino ||
      opened.st_dev != named.st_dev) {
    ::close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

bool IsRunDirectory(const std::string& dir, std::string* why) {
  auto refuse = [why](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  std::error_code error;
  const fs::file_status status = fs::symlink_status(dir, error);
  if (fs::is_symlink(status)) return refuse("is a symbolic link, not a run directory");
  if (!fs::exists(status)) return refuse("does not exist");
  if (!fs::is_directory(status)) return refuse("is a file, not a run directory");
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    if (!IsRunFile(name) || !entry.is_regular_file() || entry.is_symlink()) {
      return refuse("holds " + name + ", which pvsim run does not write: not a run directory");
    }
  }
  if (error) return refuse("cannot be read: " + error.message());
  for (const char* name : {"spec.yaml", "log.csv", "summary.json"}) {
    if (!fs::exists(fs::path(dir) / name)) {
      return refuse("has no " + std::string(name) + ": not a run directory");
    }
  }
  if (!IsRunSummary(fs::path(dir) / "summary.json")) {
    return refuse("holds a summary.json that pvsim run did not write: not a run directory");
  }
  return true;
}

std::string SummaryJson(const spec::EpisodeSpec& spec, const episode::EpisodeResult& result,
                        const std::string& gl_renderer) {
  nlohmann::json summary;
  summary["version"] = PVSIM_VERSION_STRING;
  summary["seed"] = spec.seed;
  summary["passed"] = result.passed;
  summary["outcome"] = ToString(result.outcome);
  summary["detail"] = result.detail;
  summary["start_branch"] = result.start_branch == episode::StartBranch::kUnchecked
                                ? nlohmann::json(nullptr)
                                : nlohmann::json(ToString(result.start_branch));
  summary["iterations"] = result.iterations;
  summary["final_error"] = PoseErrorJson(result.final_error);
  summary["initial_error"] = PoseErrorJson(result.initial_error);
  summary["feature_error_norm"] = {{"initial", result.initial_error_norm},
                                   {"final", result.final_error_norm}};
  summary["timing_ms"] = {{"render", result.timing_ms.render},
                          {"features", result.timing_ms.features},
                          {"control", result.timing_ms.control},
                          {"physics", result.timing_ms.physics},
                          {"total", result.timing_ms.total}};
  summary["wall_time_s"] = result.wall_time_s;
  summary["pass"] = {{"translation_mm", spec.pass.translation_mm},
                     {"rotation_deg", spec.pass.rotation_deg}};
  summary["features"] = ToString(spec.features.type);
  summary["motion"] = ToString(spec.motion.mode);
  summary["lighting"] = ToString(spec.lighting.preset);
  summary["gl_renderer"] = gl_renderer;
  return summary.dump(2) + "\n";
}

RunDirectory::RunDirectory(const std::string& out_dir) : out_dir_(out_dir) {
  fs::path target = fs::path(out_dir).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();
  const fs::path parent = target.parent_path();
  std::error_code error;
  if (!parent.empty()) fs::create_directories(parent, error);
  if (!parent.empty() && !fs::is_directory(parent)) {
    throw InputError("command line", "--out", "cannot create folder " + parent.string());
  }
  out_dir_ = target.string();
  const std::string name = target.filename().string();
  lock_path_ = (parent / ("." + name + ".lock")).string();
  lock_fd_ = LockExclusively(lock_path_);
  if (lock_fd_ < 0) {
    throw InputError("command line", "--out",
                     out_dir_ + " is in use by another pvsim run (" + lock_path_ + " is locked)");
  }
  try {
    CheckReplaceable(out_dir_);
    RemoveStaleStaging(parent, name);
    staging_dir_ = (parent / StagingName(name, ::getpid())).string();
    fs::remove_all(staging_dir_, error);
    if (!fs::create_directory(staging_dir_, error)) {
      throw InputError("command line", "--out",
                       "cannot create " + staging_dir_ + ": " + error.message());
    }
  } catch (...) {
    Unlock();
    throw;
  }
}

RunDirectory::~RunDirectory() {
  if (!published_) {
    std::error_code error;
    fs::remove_all(staging_dir_, error);
  }
  Unlock();
}

void RunDirectory::Unlock() {
  if (lock_fd_ < 0) return;
  // Unlinked while still locked: a run that opened the file meanwhile sees it replaced
  // (LockExclusively compares inodes) and refuses rather than sharing the folder.
  ::unlink(lock_path_.c_str());
  ::close(lock_fd_);
  lock_fd_ = -1;
}

std::string RunDirectory::PathOf(const std::string& name) const {
  return (fs::path(staging_dir_) / name).string();
}

void RunDirectory::WriteText(const std::string& name, const std::string& content) const {
  WriteFileAtomically(PathOf(name), content, "--out");
}

void RunDirectory::Publish() {
  // Checked again: the lock keeps other runs out, not the user.
  CheckReplaceable(out_dir_);
  std::error_code error;
  if (fs::exists(fs::symlink_status(out_dir_))) {
    // The old run moves aside first, so a crash here leaves either run whole, never a mixture.
    const std::string retired = staging_dir_ + ".old";
    fs::rename(out_dir_, retired, error);
    if (error)
      throw InputError("command line", "--out",
                       "cannot replace " + out_dir_ + ": " + error.message());
    fs::rename(staging_dir_, out_dir_, error);
    std::error_code ignored;
    fs::remove_all(retired, ignored);
  } else {
    fs::rename(staging_dir_, out_dir_, error);
  }
  if (error)
    throw InputError("command line", "--out",
                     "cannot publish " + out_dir_ + ": " + error.message());
  published_ = true;
}

}  // namespace pvsim::outputs
