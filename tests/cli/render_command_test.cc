// `pvsim render` as a user meets it: the gray image and depth are written together, and a bad
// --depth leaves --out as it was.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli/command_runner.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;
using testing::CommandOutput;
using testing::LineCount;
using testing::PvsimBinary;
using testing::ReadFileText;
using testing::RunCommand;
using testing::TemporaryFolder;

CommandOutput Render(const std::string& arguments) {
  return RunCommand(PvsimBinary() + " render scenes/default.yaml --pose desired " + arguments);
}

TEST(RenderCommandTest, WritesTheImageAndTheDepth) {
  const TemporaryFolder folder("render_command_test");
  const CommandOutput result =
      Render("--out " + (folder / "gray.png") + " --depth " + (folder / "depth.exr"));
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_GT(fs::file_size(folder / "gray.png"), 1000u);
  EXPECT_GT(fs::file_size(folder / "depth.exr"), 1000u);
}

TEST(RenderCommandTest, ABadDepthPathLeavesTheImageAsItWas) {
  const TemporaryFolder folder("render_command_test_bad_depth");
  std::ofstream(folder / "gray.png") << "the user's older image";
  for (const std::string& depth : {folder / "depth.unknown", folder / "missing/depth.exr"}) {
    const CommandOutput result = Render("--out " + (folder / "gray.png") + " --depth " + depth);
    EXPECT_EQ(result.exit_code, 2) << depth;
    EXPECT_EQ(LineCount(result.err), 1) << result.err;
    EXPECT_NE(result.err.find(depth + ": --depth: "), std::string::npos) << result.err;
    EXPECT_EQ(ReadFileText(folder / "gray.png"), "the user's older image") << depth;
  }
  int entries = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder.path())) {
    ++entries;
    EXPECT_EQ(entry.path().filename(), "gray.png");
  }
  EXPECT_EQ(entries, 1);
}

TEST(RenderCommandTest, ViewRendersAnotherSceneCameraAndRefusesAnUnknownOne) {
  const TemporaryFolder folder("render_command_test_view");
  ASSERT_EQ(Render("--out " + (folder / "wrist.png")).exit_code, 0);
  const CommandOutput outside = Render("--view outside --out " + (folder / "outside.png"));
  ASSERT_EQ(outside.exit_code, 0) << outside.err;
  EXPECT_GT(fs::file_size(folder / "outside.png"), 1000u);
  EXPECT_NE(ReadFileText(folder / "outside.png"), ReadFileText(folder / "wrist.png"));
  const CommandOutput unknown = Render("--view nope --out " + (folder / "nope.png"));
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_EQ(LineCount(unknown.err), 1) << unknown.err;
  EXPECT_NE(unknown.err.find("command line: --view: no camera 'nope' in the scene "),
            std::string::npos)
      << unknown.err;
  EXPECT_FALSE(fs::exists(folder / "nope.png"));
}

}  // namespace
}  // namespace pvsim::cli
