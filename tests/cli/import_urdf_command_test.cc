// Tests of `pvsim import-urdf` run as a user would: an --out that is the URDF or a user's file is
// refused and left as it was, a chain longer than the simulator's arm is refused, and a disk that
// fills partway leaves neither an MJCF nor a mesh folder.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli/command_runner.h"

namespace pvsim::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr char kVendorUrdf[] = "tests/data/urdf/ur5e_description/urdf/ur5e_dae.urdf";

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// A serial chain of `joints` revolute joints from base_link to link<joints>, without meshes.
std::string ChainUrdf(int joints) {
  const std::string inertial =
      "<inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" "
      "iyz=\"0\" izz=\"0.01\"/></inertial>";
  std::string urdf = "<?xml version=\"1.0\"?>\n<robot name=\"chain\">\n<link name=\"base_link\"/>\n";
  for (int i = 1; i <= joints; ++i) {
    const std::string parent = i == 1 ? "base_link" : "link" + std::to_string(i - 1);
    urdf += "<joint name=\"joint" + std::to_string(i) + "\" type=\"revolute\"><parent link=\"" +
            parent + "\"/><child link=\"link" + std::to_string(i) +
            "\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"" + (i % 2 ? "0 0 1" : "0 1 0") +
            "\"/><limit lower=\"-3\" upper=\"3\" effort=\"50\" velocity=\"2\"/></joint>\n";
    urdf += "<link name=\"link" + std::to_string(i) + "\">" + inertial + "</link>\n";
  }
  return urdf + "</robot>\n";
}

std::string Import(const std::string& urdf, const std::string& tool, const std::string& out) {
  return PvsimBinary() + " import-urdf '" + urdf + "' --tool " + tool + " --out '" + out + "'";
}

TEST(ImportUrdfCommandTest, AnOutThatIsTheUrdfOrAUsersFileIsRefusedAndLeftAsItWas) {
  const TemporaryFolder folder("import_urdf_out");
  const std::string urdf = ReadFileText(fs::path(PVSIM_SOURCE_DIR) / kVendorUrdf);
  fs::copy(fs::path(PVSIM_SOURCE_DIR) / "tests/data/urdf/ur5e_description",
           folder / "ur5e_description", fs::copy_options::recursive);
  const std::string copy = folder / "ur5e_description/urdf/ur5e_dae.urdf";
  CommandOutput result = RunCommand(Import(copy, "tool0", copy));
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_EQ(result.err, "pvsim: command line: --out: is the URDF being imported (" + copy + ")\n");
  EXPECT_EQ(ReadFileText(copy), urdf);
  EXPECT_FALSE(fs::exists(folder / "ur5e_description/urdf/ur5e_dae_meshes"));

  const std::string notes = folder / "notes.xml";
  WriteText(notes, "<mujoco model=\"mine\"/>\n");
  result = RunCommand(Import(copy, "tool0", notes));
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_EQ(result.err, "pvsim: command line: --out: " + notes +
                            " exists and is not an MJCF written by pvsim import-urdf; it is left "
                            "as it is\n");
  EXPECT_EQ(ReadFileText(notes), "<mujoco model=\"mine\"/>\n");
  EXPECT_FALSE(fs::exists(folder / "notes_meshes"));

  // An earlier import is replaced.
  const std::string arm = folder / "arm.xml";
  ASSERT_EQ(RunCommand(Import(copy, "tool0", arm)).exit_code, 0);
  ASSERT_EQ(RunCommand(Import(copy, "tool0", arm)).exit_code, 0) << result.err;
}

TEST(ImportUrdfCommandTest, AChainOfMoreJointsThanTheSimulatorsArmIsRefused) {
  const TemporaryFolder folder("import_urdf_chain");
  WriteText(folder / "chain12.urdf", ChainUrdf(12));
  WriteText(folder / "chain13.urdf", ChainUrdf(13));
  const CommandOutput twelve =
      RunCommand(Import(folder / "chain12.urdf", "link12", folder / "chain12.xml"));
  EXPECT_EQ(twelve.exit_code, 0) << twelve.err;
  const CommandOutput thirteen =
      RunCommand(Import(folder / "chain13.urdf", "link13", folder / "chain13.xml"));
  EXPECT_EQ(thirteen.exit_code, 2);
  EXPECT_EQ(thirteen.err, "pvsim: " + folder / "chain13.urdf" +
                              ": chain: 13 revolute or continuous joints from base_link to link13, "
                              "expected at most 12 (the simulator's arm vectors hold that many); joints off "
                              "this chain, prismatic ones too, are locked and not counted\n");
  EXPECT_FALSE(fs::exists(folder / "chain13.xml"));
}

TEST(ImportUrdfCommandTest, AUrdfOfMoreThan16MiBIsRefusedUnread) {
  const TemporaryFolder folder("import_urdf_huge");
  { std::ofstream create(folder / "huge.urdf"); }
  fs::resize_file(folder / "huge.urdf", (std::uintmax_t{16} << 20) + 1);  // sparse
  const CommandOutput result =
      RunCommand(Import(folder / "huge.urdf", "tool0", folder / "huge.xml"));
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_EQ(result.err, "pvsim: " + folder / "huge.urdf" + ": is larger than 16 MiB\n");
  EXPECT_FALSE(fs::exists(folder / "huge.xml"));
}

// RLIMIT_FSIZE fails each write past its size with EFBIG (SIGXFSZ ignored), as a disk that fills
// partway fails one with ENOSPC: the smaller meshes are written, a larger one is not.
TEST(ImportUrdfCommandTest, ADiskFullPartwayLeavesNeitherTheMjcfNorAMeshFolder) {
  const TemporaryFolder folder("import_urdf_full");
  const std::string whole = folder / "whole.xml";
  ASSERT_EQ(RunCommand(Import(std::string(PVSIM_SOURCE_DIR) + "/" + kVendorUrdf, "tool0", whole))
                .exit_code,
            0);
  std::uintmax_t smallest = UINTMAX_MAX;
  std::uintmax_t largest = 0;
  for (const auto& entry : fs::directory_iterator(folder / "whole_meshes")) {
    smallest = std::min(smallest, entry.file_size());
    largest = std::max(largest, entry.file_size());
  }
  ASSERT_LT(smallest, largest);
  const std::string limited = "bash -c \"trap '' XFSZ; exec prlimit --fsize=" +
                              std::to_string((smallest + largest) / 2) + " " +
                              Import(std::string(PVSIM_SOURCE_DIR) + "/" + kVendorUrdf, "tool0",
                                     folder / "arm.xml") +
                              "\"";
  const CommandOutput result = RunCommand(limited);
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_EQ(LineCount(result.err), 1) << result.err;
  EXPECT_THAT(result.err, HasSubstr(folder / "arm_meshes/"));
  EXPECT_THAT(result.err, HasSubstr("--out: cannot write the file"));
  EXPECT_FALSE(fs::exists(folder / "arm.xml"));
  EXPECT_FALSE(fs::exists(folder / "arm_meshes"));
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(folder.path())) ++entries;
  EXPECT_EQ(entries, 2);  // whole.xml and whole_meshes/
}

}  // namespace
}  // namespace pvsim::testing
