// An imported vendor arm in pvsim's standard scene, as a user would run it: its visual meshes show
// in `pvsim render`, its collision meshes stay out of the images, and the small case of
// docs/cases.md passes on it in dynamic mode — the 6-joint mesh arm through an edited scene and
// through the spec key `arm`, the 7-joint Panda-like arm through `arm`.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli/command_runner.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;
using testing::CommandOutput;
using testing::PvsimBinary;
using testing::ReadFileText;
using testing::RunCommand;
using testing::TemporaryFolder;

constexpr char kVendorUrdf[] = "tests/data/urdf/ur5e_description/urdf/ur5e_dae.urdf";
constexpr char kStandardInclude[] = "<include file=\"../models/ur10e/ur10e.xml\"/>";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

/// The lines of `mjcf` rewritten by `edit` (a line it returns empty is dropped).
template <typename Edit>
std::string EditLines(const std::string& mjcf, Edit edit) {
  std::istringstream in(mjcf);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    line = edit(line);
    if (!line.empty()) out += line + "\n";
  }
  return out;
}

/// The COLLADA variant imported into FOLDER/models/ with --scene-dir FOLDER/scenes, the standard
/// scene including it from FOLDER/scenes/, and the small dynamic case pointed at that scene.
class ImportedArmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(folder_ / "models");
    fs::create_directories(folder_ / "scenes");
    const CommandOutput imported =
        RunCommand(PvsimBinary() + " import-urdf " + kVendorUrdf + " --tool tool0 --out " +
                   (folder_ / "models/ur5e.xml") + " --scene-dir " + (folder_ / "scenes"));
    ASSERT_EQ(imported.exit_code, 0) << imported.err;
    WriteScene("scene.xml", ReadFileText(folder_ / "models/ur5e.xml"));
    spec_ = folder_ / "small.yaml";
    std::ofstream(spec_) << Replace(ReadFileText("scenes/cases/small-lwt-dynamic.yaml"),
                                    "scene: scenes/ur10e_target.xml",
                                    "scene: " + (folder_ / "scenes/scene.xml"));
  }

  /// Writes scenes/NAME: the standard scene with the arm `mjcf` (saved as models/NAME.arm.xml).
  void WriteScene(const std::string& name, const std::string& mjcf) const {
    const std::string arm = "models/" + name + ".arm.xml";
    std::ofstream(folder_ / arm) << mjcf;
    std::ofstream(folder_ / ("scenes/" + name))
        << Replace(ReadFileText("scenes/ur10e_target.xml"), kStandardInclude,
                   "<include file=\"../" + arm + "\"/>");
  }

  /// The outside view (gray) at the desired pose of the spec with scene `scene`.
  cv::Mat RenderOutside(const std::string& scene) const {
    const std::string image = folder_ / (scene + ".png");
    const CommandOutput rendered =
        RunCommand(PvsimBinary() + " render " + spec_ +
                   " --pose desired --view outside --set scene=" + (folder_ / ("scenes/" + scene)) +
                   " --out " + image);
    EXPECT_EQ(rendered.exit_code, 0) << rendered.err;
    return cv::imread(image, cv::IMREAD_GRAYSCALE);
  }

  TemporaryFolder folder_{"imported_arm_test"};
  std::string spec_;
};

TEST_F(ImportedArmTest, VisualMeshesShowInTheOutsideViewAndCollisionMeshesDoNot) {
  const std::string mjcf = ReadFileText(folder_ / "models/ur5e.xml");
  // The same arm with its visual meshes moved to a hidden geom group, and with its collision geoms
  // removed.
  WriteScene("hidden_visuals.xml", EditLines(mjcf, [](std::string line) {
               if (line.find("_visual_") != std::string::npos &&
                   line.find("type=\"mesh\"") != std::string::npos) {
                 line = Replace(line, "group=\"2\"", "group=\"5\"");
               }
               return line;
             }));
  WriteScene("no_collisions.xml", EditLines(mjcf, [](const std::string& line) {
               return line.find("_collision_") != std::string::npos &&
                              line.find("<geom") != std::string::npos
                          ? std::string()
                          : line;
             }));
  const cv::Mat full = RenderOutside("scene.xml");
  const cv::Mat hidden = RenderOutside("hidden_visuals.xml");
  const cv::Mat without_collisions = RenderOutside("no_collisions.xml");
  ASSERT_FALSE(full.empty());
  ASSERT_FALSE(hidden.empty());
  ASSERT_FALSE(without_collisions.empty());
  cv::Mat difference;
  cv::absdiff(full, hidden, difference);
  const int mesh_pixels = cv::countNonZero(difference > 8);
  std::printf("outside view %dx%d: %d pixels change when the visual meshes are hidden\n", full.cols,
              full.rows, mesh_pixels);
  EXPECT_GT(mesh_pixels, 500);  // the arm spans a few thousand pixels of the 320×240 view
  cv::absdiff(full, without_collisions, difference);
  EXPECT_EQ(cv::countNonZero(difference), 0) << "collision geoms show in the image";
}

TEST_F(ImportedArmTest, SmallCasePassesInDynamicMode) {
  const std::string run = folder_ / "run";
  const CommandOutput result = RunCommand(PvsimBinary() + " run " + spec_ + " --out " + run);
  std::printf("%s", result.out.c_str());
  EXPECT_EQ(result.exit_code, 0) << result.err;
  const std::string summary = ReadFileText(run + "/summary.json");
  EXPECT_NE(summary.find("\"passed\": true"), std::string::npos) << summary;
}

/// Imports `urdf` into FOLDER/NAME/NAME.xml (meshes beside it, no --scene-dir) and writes
/// FOLDER/NAME.yaml: the small dynamic case with `arm: NAME/NAME.xml`, relative to the spec.
std::string WriteArmSpec(const TemporaryFolder& folder, const std::string& urdf,
                         const std::string& name) {
  fs::create_directories(folder / name);
  const CommandOutput imported =
      RunCommand(PvsimBinary() + " import-urdf " + urdf + " --tool tool0 --out " +
                 (folder / (name + "/" + name + ".xml")));
  EXPECT_EQ(imported.exit_code, 0) << imported.err;
  const std::string spec = folder / (name + ".yaml");
  std::ofstream(spec) << ReadFileText("scenes/cases/small-lwt-dynamic.yaml") << "arm: " << name
                      << "/" << name << ".xml\n";
  return spec;
}

/// Runs `spec` (with `options`) into FOLDER/run_NAME, expects it to pass, and returns the log's
/// header.
std::string ExpectSmallCasePasses(const TemporaryFolder& folder, const std::string& spec,
                                  const std::string& name, const std::string& options = "") {
  const std::string run = folder / ("run_" + name);
  const CommandOutput result =
      RunCommand(PvsimBinary() + " run " + spec + " --out " + run + options);
  std::printf("%s", result.out.c_str());
  EXPECT_EQ(result.exit_code, 0) << result.err;
  const std::string summary = ReadFileText(run + "/summary.json");
  EXPECT_NE(summary.find("\"passed\": true"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"outcome\": \"converged\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"start_branch\": \"desired\""), std::string::npos) << summary;
  // The resolved spec names the arm by its absolute path, so that it runs again from anywhere.
  EXPECT_NE(
      ReadFileText(run + "/spec.yaml").find("arm: \"" + (folder / (name + "/" + name + ".xml"))),
      std::string::npos);
  const std::string log = ReadFileText(run + "/log.csv");
  return log.substr(0, log.find('\n'));
}

TEST(ImportedArmKeyTest, SmallCasePassesOnTheSixJointMeshArm) {
  TemporaryFolder folder("imported_arm_key_6");
  const std::string spec = WriteArmSpec(folder, kVendorUrdf, "ur5e");
  const std::string header = ExpectSmallCasePasses(folder, spec, "ur5e");
  EXPECT_NE(header.find(",q_6,qdot_cmd_1,"), std::string::npos) << header;
}

TEST(ImportedArmKeyTest, SmallCasePassesOnTheSevenJointArm) {
  TemporaryFolder folder("imported_arm_key_7");
  const std::string spec = WriteArmSpec(folder, "tests/data/urdf/panda_like.urdf", "panda");
  const CommandOutput info = RunCommand(PvsimBinary() + " info " + spec);
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("arm      " + (folder / "panda/panda.xml")), std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find(" 7 joints, 7 actuators"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("panda_joint7"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("desired  reachable"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("path     the straight path from the start to the desired pose, by IK "
                          "at 51 poses:\n         nearest joint limit "),
            std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("least manipulability "), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("\nbranch   the straight path from the desired joints reaches the start, "
                          "at other joints than the start's\n         (7 joints"),
            std::string::npos)
      << info.out;
  EXPECT_EQ(info.out.find("base     "), std::string::npos) << info.out;
  const CommandOutput moved =
      RunCommand(PvsimBinary() + " info " + spec + " --set 'arm_base.translation=[0.05,0,0]'");
  EXPECT_EQ(moved.exit_code, 0) << moved.err;
  EXPECT_NE(moved.out.find("base     moved by [0.05, 0, 0] m and turned by roll, pitch, yaw [0, 0, "
                           "0] deg (arm_base)\n"),
            std::string::npos)
      << moved.out;
  const std::string header = ExpectSmallCasePasses(folder, spec, "panda", " --video");
  // The video, its outside view showing the 7-joint arm.
  EXPECT_GT(fs::file_size(folder / "run_panda/video.mp4"), 10000u);
  // Seven columns each of q, commanded and actual q̇.
  EXPECT_NE(header.find(",q_7,qdot_cmd_1,"), std::string::npos) << header;
  EXPECT_NE(header.find(",qdot_cmd_7,qdot_1,"), std::string::npos) << header;
  EXPECT_NE(header.find(",qdot_7,t_x_mm,"), std::string::npos) << header;
}

TEST(ImportedArmKeyTest, ArmThatCannotReachTheDesiredPoseIsOneLineExit2) {
  TemporaryFolder folder("imported_arm_key_far");
  const std::string spec = WriteArmSpec(folder, "tests/data/urdf/panda_like.urdf", "panda");
  // 1.5 m above the target is beyond the Panda's 0.86 m reach from its pedestal.
  const CommandOutput result = RunCommand(PvsimBinary() + " run " + spec +
                                          " --set target.depth=1.5 --out " + (folder / "run"));
  EXPECT_EQ(result.exit_code, 2);
  const std::string expected = "pvsim: " + (folder / "panda/panda.xml") + ": arm (given in " +
                               spec +
                               "): does not reach the desired pose 1.500000 m above the scene's "
                               "target: camera pose not reached: ";
  EXPECT_EQ(result.err.substr(0, expected.size()), expected) << result.err;
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  // info refuses it as run does; render draws the arm where the IK stopped, with a warning.
  const CommandOutput info = RunCommand(PvsimBinary() + " info " + spec + " --set target.depth=1.5");
  EXPECT_EQ(info.exit_code, 2) << info.err;
  const std::string picture = folder / "unreachable.png";
  const CommandOutput render = RunCommand(PvsimBinary() + " render " + spec +
                                          " --set target.depth=1.5 --view outside --out " + picture);
  EXPECT_EQ(render.exit_code, 0) << render.err;
  EXPECT_NE(render.err.find("pvsim render: warning: " + (folder / "panda/panda.xml") +
                            ": arm (given in " + spec + "): does not reach"),
            std::string::npos)
      << render.err;
  EXPECT_TRUE(fs::exists(picture));
}

}  // namespace
}  // namespace pvsim::cli
