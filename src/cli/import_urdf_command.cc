// The `pvsim import-urdf` subcommand: URDF arm + camera mount → includable MJCF and its meshes,
// through import::ImportUrdf.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "core/errors.h"
#include "import/urdf_import.h"

namespace pvsim::cli {
namespace {

struct ImportUrdfArguments {
  std::string urdf_path;
  std::string out_path;
  std::vector<double> camera_mount;   // x y z (m) roll pitch yaw (rad)
  std::vector<std::string> packages;  // NAME=DIR
  std::vector<std::string> locks;     // JOINT=VALUE
  std::string scene_dir;              // folder of the scene that will include the MJCF
  import::UrdfImportOptions options;
};

/// NAME=VALUE pairs of a repeatable option, in the order given.
std::vector<std::pair<std::string, std::string>> ParsePairs(const std::vector<std::string>& pairs,
                                                            const std::string& option,
                                                            const std::string& form) {
  std::vector<std::pair<std::string, std::string>> parsed;
  for (const std::string& pair : pairs) {
    const size_t equals = pair.find('=');
    if (equals == 0 || equals == std::string::npos || equals + 1 == pair.size()) {
      throw InputError("command line", option, "expected " + form + ", got '" + pair + "'");
    }
    parsed.emplace_back(pair.substr(0, equals), pair.substr(equals + 1));
  }
  return parsed;
}

/// JOINT=VALUE pairs of --lock, the value a finite number (rad or m).
std::vector<std::pair<std::string, double>> ParseLocks(const std::vector<std::string>& locks) {
  std::vector<std::pair<std::string, double>> parsed;
  for (const auto& [joint, text] : ParsePairs(locks, "--lock", "JOINT=VALUE")) {
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !std::isfinite(value)) {
      throw InputError("command line", "--lock",
                       "expected JOINT=VALUE with a finite number, got '" + joint + "=" + text +
                           "'");
    }
    parsed.emplace_back(joint, value);
  }
  return parsed;
}

/// Refuses an --out that is the URDF itself or any existing file but an earlier import's MJCF:
/// the import replaces only what it wrote.
void CheckOutReplacesOnlyAnEarlierImport(const std::string& urdf_path, const std::string& out_path) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (fs::equivalent(urdf_path, out_path, error)) {
    throw InputError("command line", "--out", "is the URDF being imported (" + out_path + ")");
  }
  if (!fs::exists(fs::symlink_status(out_path, error))) return;
  std::ifstream existing(out_path, std::ios::binary);
  std::string head(sizeof(import::kImportedMjcfHeader) - 1, '\0');
  existing.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (!fs::is_regular_file(out_path, error) || !existing || head != import::kImportedMjcfHeader) {
    throw InputError("command line", "--out",
                     out_path + " exists and is not an MJCF written by pvsim import-urdf; it is "
                     "left as it is");
  }
}

void RunImportUrdf(const ImportUrdfArguments& arguments) {
  CheckOutReplacesOnlyAnEarlierImport(arguments.urdf_path, arguments.out_path);
  import::UrdfImportOptions options = arguments.options;
  if (!arguments.camera_mount.empty()) {
    if (arguments.camera_mount.size() != 6) {
      throw InputError("command line", "--camera-mount",
                       "expected 6 values (x y z in m, roll pitch yaw in rad), got " +
                           std::to_string(arguments.camera_mount.size()));
    }
    options.camera_position = Eigen::Vector3d(arguments.camera_mount[0], arguments.camera_mount[1],
                                              arguments.camera_mount[2]);
    options.camera_rpy = Eigen::Vector3d(arguments.camera_mount[3], arguments.camera_mount[4],
                                         arguments.camera_mount[5]);
  }
  options.packages.packages = ParsePairs(arguments.packages, "--package", "NAME=DIR");
  options.locked_joints = ParseLocks(arguments.locks);
  if (const char* ros_package_path = std::getenv("ROS_PACKAGE_PATH")) {
    options.packages.ros_package_path = ros_package_path;
  }
  // Meshes go to a folder named after the MJCF, so that two arms can share a folder.
  options.mesh_directory = std::filesystem::path(arguments.out_path).stem().string() + "_meshes";
  if (!arguments.scene_dir.empty()) {
    namespace fs = std::filesystem;
    std::error_code error;
    const fs::path meshes =
        fs::weakly_canonical(fs::absolute(arguments.out_path, error).parent_path(), error) /
        options.mesh_directory;
    const fs::path scene = fs::weakly_canonical(fs::absolute(arguments.scene_dir, error), error);
    if (error) throw InputError("command line", "--scene-dir", "cannot resolve the folder");
    options.mesh_reference_directory = meshes.lexically_relative(scene).generic_string();
  }
  const import::ImportedArm arm = import::ImportUrdf(arguments.urdf_path, options);
  import::WriteImportedArm(arm, arguments.out_path);
  for (const std::string& note : arm.notes) std::cout << "import-urdf: " << note << "\n";
  std::cout << "import-urdf: wrote " << arguments.out_path;
  if (!arm.meshes.empty()) {
    std::cout << " and " << arm.meshes.size() << " meshes in " << options.mesh_directory << "/";
  }
  std::cout << ": " << arm.robot_name << ", " << arm.joints.size() << " joints from "
            << arm.root_link << " to " << arm.tool_link << ", camera wrist_camera\n";
}

}  // namespace

void AddImportUrdfCommand(CLI::App& app, CommandContext&) {
  auto arguments = std::make_shared<ImportUrdfArguments>();
  CLI::App* command = app.add_subcommand("import-urdf",
                                         "Convert a URDF arm of 6 or more joints (meshes, "
                                         "package:// paths; joints off the chain locked) and a "
                                         "wrist-camera mount into MJCF with servos");
  command->add_option("urdf", arguments->urdf_path, "URDF file of the arm")->required();
  command
      ->add_option("--tool", arguments->options.tool_link,
                   "link that carries the camera (e.g. tool0)")
      ->required();
  command
      ->add_option("--out", arguments->out_path,
                   "MJCF file to write; meshes go to OUT_STEM_meshes/ beside it")
      ->required();
  command
      ->add_option("--package", arguments->packages,
                   "NAME=DIR: where package://NAME/ points (repeatable; before ROS_PACKAGE_PATH "
                   "and the package.xml above the URDF)")
      ->allow_extra_args(false);
  command
      ->add_option("--lock", arguments->locks,
                   "JOINT=VALUE: where a joint off the chain (a finger, a head pan) is locked, rad "
                   "or m (repeatable); default 0, or its nearest limit")
      ->allow_extra_args(false);
  command->add_option("--scene-dir", arguments->scene_dir,
                      "folder of the scene that will include the MJCF (MuJoCo reads mesh files "
                      "relative to it); default: the MJCF's own folder");
  command
      ->add_option("--continuous-range", arguments->options.continuous_range,
                   "range ±RAD given to continuous joints")
      ->capture_default_str();
  command
      ->add_option("--camera-mount", arguments->camera_mount,
                   "CV camera frame in the tool frame: x y z (m) roll pitch yaw (rad); default 0 0 "
                   "0.05 0 0 0")
      ->expected(6);
  command
      ->add_option("--camera-fovy-deg", arguments->options.camera_fovy_deg,
                   "vertical field of view (deg)")
      ->capture_default_str();
  command
      ->add_option("--servo-hz", arguments->options.servo_bandwidth_hz,
                   "servo natural frequency at each joint's tuning inertia: the larger at q = 0 "
                   "and mid-range, or the workspace's largest when over 2 times that (Hz)")
      ->capture_default_str();
  command
      ->add_option("--damping-ratio", arguments->options.servo_damping_ratio, "servo damping ratio")
      ->capture_default_str();
  command
      ->add_option("--armature", arguments->options.armature,
                   "one armature per joint (kg m^2), root to tool; default 1.8e-3 s^2 x effort")
      ->expected(1, 64);
  command
      ->add_option("--damping", arguments->options.damping,
                   "one damping per joint (N m s/rad); default URDF <dynamics> or 0.02 s x effort")
      ->expected(1, 64);
  command->callback([arguments]() { RunImportUrdf(*arguments); });
}

}  // namespace pvsim::cli
