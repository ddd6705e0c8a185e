// Writing and publishing run directories; the summary's JSON layout.
#include "episode/run_directory.h"

#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "episode/atomic_file.h"

namespace pvsim::episode {
namespace {

namespace fs = std::filesystem;

nlohmann::json PoseErrorJson(const PoseErrorReport& error) {
  return {
      {"translation_mm",
       {error.translation_mm.x(), error.translation_mm.y(), error.translation_mm.z()}},
      {"rotation_deg", {error.rotation_deg.x(), error.rotation_deg.y(), error.rotation_deg.z()}},
      {"translation_norm_mm", error.translation_norm_mm},
      {"rotation_norm_deg", error.rotation_norm_deg}};
}

}  // namespace

std::string SummaryJson(const EpisodeSpec& spec, const EpisodeResult& result,
                        const std::string& gl_renderer) {
  nlohmann::json summary;
  summary["version"] = PVSIM_VERSION_STRING;
  summary["seed"] = spec.seed;
  summary["passed"] = result.passed;
  summary["outcome"] = ToString(result.outcome);
  summary["detail"] = result.detail;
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
  staging_dir_ =
      (parent / ("." + target.filename().string() + ".partial-" + std::to_string(::getpid())))
          .string();
  fs::remove_all(staging_dir_, error);
  if (!fs::create_directory(staging_dir_, error)) {
    throw InputError("command line", "--out",
                     "cannot create " + staging_dir_ + ": " + error.message());
  }
}

RunDirectory::~RunDirectory() {
  if (published_) return;
  std::error_code error;
  fs::remove_all(staging_dir_, error);
}

std::string RunDirectory::PathOf(const std::string& name) const {
  return (fs::path(staging_dir_) / name).string();
}

void RunDirectory::WriteText(const std::string& name, const std::string& content) const {
  WriteFileAtomically(PathOf(name), content, "--out");
}

void RunDirectory::Publish() {
  std::error_code error;
  if (fs::exists(out_dir_)) {
    // The old run moves aside first, so a crash here leaves either run whole, never a mixture.
    const std::string retired = staging_dir_ + ".old";
    fs::rename(out_dir_, retired, error);
    if (error)
      throw InputError("command line", "--out",
                       "cannot replace " + out_dir_ + ": " + error.message());
    fs::rename(staging_dir_, out_dir_, error);
    fs::remove_all(retired);
  } else {
    fs::rename(staging_dir_, out_dir_, error);
  }
  if (error)
    throw InputError("command line", "--out",
                     "cannot publish " + out_dir_ + ": " + error.message());
  published_ = true;
}

}  // namespace pvsim::episode
