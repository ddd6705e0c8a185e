// Tests of URDF resource lookup and mesh reading: package folders, URLs, and what MuJoCo gets from
// each mesh format (kept, or converted with Assimp).
#include "import/urdf_resources.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace pvsim::import {
namespace {

namespace fs = std::filesystem;

constexpr char kPackage[] = "tests/data/urdf/ur5e_description";

fs::path SourcePath(const std::string& relative) { return fs::path(PVSIM_SOURCE_DIR) / relative; }

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class UrdfResourcesTest : public ::testing::Test {
 protected:
  UrdfResourcesTest() { fs::create_directories(folder_); }
  ~UrdfResourcesTest() override {
    std::error_code ignored;
    fs::remove_all(folder_, ignored);
  }
  fs::path Write(const std::string& name, const std::string& text) const {
    std::ofstream(folder_ / name, std::ios::binary) << text;
    return folder_ / name;
  }
  const fs::path folder_ =
      fs::temp_directory_path() / ("pvsim_urdf_resources_test_" + std::to_string(::getpid()));
};

TEST_F(UrdfResourcesTest, ReadsThePackageName) {
  EXPECT_EQ(PackageName(SourcePath(kPackage) / "package.xml"), "ur5e_description");
  EXPECT_EQ(PackageName(Write("package.xml", "<package><version>1</version></package>")), "");
  EXPECT_EQ(PackageName(folder_ / "missing.xml"), "");
}

TEST_F(UrdfResourcesTest, ResolvesPathsUrlsAndPackages) {
  const fs::path urdf = SourcePath(kPackage) / "urdf/ur5e_stl.urdf";
  const PackageLocations none;
  EXPECT_EQ(ResolveResource("../meshes/a.stl", urdf, none), urdf.parent_path() / "../meshes/a.stl");
  EXPECT_EQ(ResolveResource("/abs/a.stl", urdf, none), fs::path("/abs/a.stl"));
  EXPECT_EQ(ResolveResource("file:///abs/a.stl", urdf, none), fs::path("/abs/a.stl"));
  // The package.xml above the URDF, unless an option names the package first.
  EXPECT_EQ(ResolveResource("package://ur5e_description/meshes/a.stl", urdf, none),
            SourcePath(kPackage) / "meshes/a.stl");
  PackageLocations option;
  option.packages = {{"ur5e_description", "/elsewhere"}};
  option.ros_package_path = SourcePath("tests/data/urdf").string();
  EXPECT_EQ(ResolveResource("package://ur5e_description/meshes/a.stl", urdf, option),
            fs::path("/elsewhere/meshes/a.stl"));
  PackageLocations ros;
  ros.ros_package_path = "/nonexistent::" + SourcePath("tests/data").string();
  EXPECT_EQ(ResolveResource("package://ur5e_description/m.stl", folder_ / "x.urdf", ros),
            SourcePath(kPackage) / "m.stl");
  EXPECT_THROW(ResolveResource("package://ur5e_description/m.stl", folder_ / "x.urdf", none),
               ResourceError);
}

TEST_F(UrdfResourcesTest, KeepsBinaryStlAndTriangleObjByteForByte) {
  const fs::path stl = SourcePath(kPackage) / "meshes/visual/wrist3.stl";
  const MeshFile binary = ReadMeshForMujoco(stl);
  EXPECT_EQ(binary.extension, ".stl");
  EXPECT_EQ(binary.bytes, ReadText(stl));
  EXPECT_EQ(binary.triangles, 96);
  const fs::path obj = SourcePath(kPackage) / "meshes/visual/wrist3.obj";
  const MeshFile kept = ReadMeshForMujoco(obj);
  EXPECT_EQ(kept.extension, ".obj");
  EXPECT_EQ(kept.bytes, ReadText(obj));
  EXPECT_EQ(kept.triangles, 96);
}

/// The triangle count a binary STL's header states, checked against its size.
long BinaryStlTriangles(const std::string& bytes) {
  std::uint32_t count = 0;
  if (bytes.size() < 84) return -1;
  std::memcpy(&count, bytes.data() + 80, sizeof(count));
  return bytes.size() == 84 + 50 * static_cast<size_t>(count) ? static_cast<long>(count) : -1;
}

TEST_F(UrdfResourcesTest, ConvertsAsciiStlPolygonObjAndColladaToBinaryStl) {
  const MeshFile ascii = ReadMeshForMujoco(SourcePath(kPackage) / "meshes/visual/wrist1_ascii.stl");
  EXPECT_EQ(ascii.extension, ".stl");
  EXPECT_EQ(BinaryStlTriangles(ascii.bytes), 96);
  // A unit square as one quad: two triangles.
  const MeshFile quad =
      ReadMeshForMujoco(Write("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"));
  EXPECT_EQ(quad.extension, ".stl");
  EXPECT_EQ(BinaryStlTriangles(quad.bytes), 2);
  // COLLADA: every instance of a geometry in the scene graph counts, each with its transform.
  std::string dae = ReadText(SourcePath(kPackage) / "meshes/visual/wrist3.dae");
  const std::string end = "</node>";
  dae.insert(dae.find(end) + end.size(),
             "<node id=\"copy\"><translate>0 0 500</translate>"
             "<instance_geometry url=\"#wrist3-mesh\"/></node>");
  const MeshFile twice = ReadMeshForMujoco(Write("twice.dae", dae));
  EXPECT_EQ(twice.extension, ".stl");
  EXPECT_EQ(twice.triangles, 192);
  EXPECT_EQ(BinaryStlTriangles(twice.bytes), 192);
}

TEST_F(UrdfResourcesTest, RefusesWhatMujocoCouldNotUse) {
  const auto problem = [](const fs::path& path) {
    try {
      ReadMeshForMujoco(path);
    } catch (const ResourceError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(problem(folder_ / "missing.stl"), "no such file");
  EXPECT_EQ(problem(Write("empty.obj", "")), "the file is empty");
  EXPECT_EQ(problem(Write("text.stl", "not a mesh at all, and not 84 + 50 n bytes long")),
            "neither binary STL (size does not match its triangle count) nor ASCII STL");
  EXPECT_EQ(problem(Write("points.obj", "v 0 0 0\nv 1 0 0\n")), "the mesh has no triangles");
  EXPECT_EQ(problem(Write("a.ply", "ply\n")),
            "unsupported mesh format '.ply' (STL, OBJ and COLLADA .dae are)");
}

// Assimp 5.2 never returns (and keeps allocating) on a COLLADA index list holding "$0" (found by
// fuzzing): the conversion runs in a child process that is stopped after its time.
TEST_F(UrdfResourcesTest, AMeshOnWhichAssimpNeverReturnsIsRefusedInBoundedTimeAndMemory) {
  std::string dae = ReadText(SourcePath(kPackage) / "meshes/visual/wrist3.dae");
  const std::size_t list = dae.find("<p>");
  ASSERT_NE(list, std::string::npos);
  dae.insert(list + 3, "$");  // "<p>$0 1 2 ...": Assimp 5.2 loops, allocating
  const auto start = std::chrono::steady_clock::now();
  try {
    ReadMeshForMujoco(Write("loops.dae", dae));
    ADD_FAILURE() << "no error";
  } catch (const ResourceError& e) {
    // The child stops at 4 GiB of memory (11-13 s on the idle machine) or at the deadline,
    // whichever comes first: under load, or under AddressSanitizer (no memory limit), the deadline.
    EXPECT_THAT(std::string(e.what()),
                ::testing::AnyOf(
                    "Assimp needed more than 4 GiB of memory to read it: a malformed file",
                    "Assimp did not finish reading it within 20 s (a malformed file; or convert "
                    "it to binary STL beforehand)"));
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
}

}  // namespace
}  // namespace pvsim::import
