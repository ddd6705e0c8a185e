// Tests of scene loading: names resolved, the thesis intrinsics, and input errors that name the
// field.
#include "world/world.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "support/redundant_arm.h"
#include "support/scene.h"

namespace pvsim::world {
namespace {

using ::testing::HasSubstr;

std::string LoadError(const WorldOptions& options) {
  try {
    World world(options);
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

TEST(WorldTest, LoadsSceneWithSixJointArmAndThesisCamera) {
  const World world(testing::ThesisWorldOptions());
  EXPECT_NEAR(world.intrinsics().fy, 870.0, 1e-9);
  EXPECT_DOUBLE_EQ(world.intrinsics().cx, 159.5);
  EXPECT_EQ(world.arm_dof(), 6);
  EXPECT_EQ(world.model()->nu, world.arm_dof());
  for (int i = 0; i < world.arm_dof(); ++i) {
    EXPECT_GE(world.actuator_ids()[i], 0);
    EXPECT_LT(world.lower_limits()[i], world.upper_limits()[i]);
    EXPECT_GT(world.velocity_limits()[i], 0.5);
  }
  EXPECT_DOUBLE_EQ(world.target_half_size().x(), 0.3);
  EXPECT_DOUBLE_EQ(world.target_half_size().y(), 0.215);
  EXPECT_EQ(world.model()->vis.headlight.active, 0);
  EXPECT_EQ(world.model()->vis.quality.offsamples, 0);
  for (const std::string light : {"key", "fill", "spot"})
    EXPECT_GE(world.FindLight(light, "light"), 0);
}

TEST(WorldTest, SwappedInSevenJointArmReplacesTheScenesOwn) {
  const testing::PandaLikeArm panda;
  const World world(panda.In(testing::ThesisWorldOptions()));
  ASSERT_EQ(world.arm_dof(), 7);
  EXPECT_EQ(world.model()->nu, 7);
  EXPECT_EQ(world.model()->nq, 7);  // the UR10e is gone
  EXPECT_EQ(mj_name2id(world.model(), mjOBJ_JOINT, "shoulder_pan_joint"), -1);
  for (int i = 0; i < world.arm_dof(); ++i) {
    EXPECT_STREQ(mj_id2name(world.model(), mjOBJ_JOINT, world.joint_ids()[i]),
                 ("panda_joint" + std::to_string(i + 1)).c_str());
    EXPECT_GE(world.actuator_ids()[i], 0);
    // The scene's home key has six values: the home of a 7-joint arm is mid-range.
    EXPECT_DOUBLE_EQ(world.home()[i], 0.5 * (world.lower_limits()[i] + world.upper_limits()[i]));
  }
  // The standard scene's target, lights and outside camera stay.
  EXPECT_DOUBLE_EQ(world.target_half_size().x(), 0.3);
  EXPECT_GE(world.FindLight("spot", "light"), 0);
  EXPECT_GE(mj_name2id(world.model(), mjOBJ_CAMERA, "outside"), 0);
  WorldState state(world);
  EXPECT_EQ(state.JointPositions(world), world.home());
}

// The arm's geoms, against MuJoCo's kinematics: exactly the geoms whose world pose changes when
// every arm joint turns, for the scene's UR10e and a swapped-in 7-joint arm.
TEST(WorldTest, ArmGeomsAreTheGeomsTheJointsMove) {
  const testing::PandaLikeArm panda;
  for (const WorldOptions& options : {testing::ThesisWorldOptions(),
                                      panda.In(testing::ThesisWorldOptions())}) {
    const World world(options);
    WorldState state(world);
    const mjModel* m = world.model();
    mjData* data = state.data();
    mj_kinematics(m, data);
    const std::vector<mjtNum> xpos(data->geom_xpos, data->geom_xpos + 3 * m->ngeom);
    const std::vector<mjtNum> xmat(data->geom_xmat, data->geom_xmat + 9 * m->ngeom);
    JointVector q = state.JointPositions(world);
    for (int i = 0; i < world.arm_dof(); ++i) q[i] += 0.3;
    state.SetJointPositions(world, q);
    mj_kinematics(m, data);
    std::vector<int> moved;
    for (int g = 0; g < m->ngeom; ++g) {
      double change = 0.0;
      for (int k = 0; k < 3; ++k) change += std::abs(data->geom_xpos[3 * g + k] - xpos[3 * g + k]);
      for (int k = 0; k < 9; ++k) change += std::abs(data->geom_xmat[9 * g + k] - xmat[9 * g + k]);
      if (change > 1e-9) moved.push_back(g);
    }
    EXPECT_EQ(world.arm_geom_ids(), moved);
    EXPECT_GT(moved.size(), 5u);
    EXPECT_LT(moved.size(), static_cast<std::size_t>(m->ngeom));  // the target, floor, table stay
    EXPECT_TRUE(std::is_sorted(moved.begin(), moved.end()));
  }
}

// The rotation about one axis by `degrees` as MJCF's xyaxes (the rotated x and y axes), written
// from the geometry rather than composed the way World composes roll, pitch and yaw.
std::string XyAxes(char axis, double degrees) {
  const double c = std::cos(degrees * M_PI / 180.0);
  const double s = std::sin(degrees * M_PI / 180.0);
  std::ostringstream text;
  text.precision(17);
  if (axis == 'x') text << "1 0 0 0 " << c << ' ' << s;
  if (axis == 'y') text << c << " 0 " << -s << " 0 1 0";
  if (axis == 'z') text << c << ' ' << s << " 0 " << -s << ' ' << c << " 0";
  return text.str();
}

// arm_base against MuJoCo's own kinematics of a moved model: the arm's file with its top body
// inside bodies that translate, yaw, pitch and roll it, as MJCF composes nested frames. The camera
// and every arm body are where that model puts them, at several postures.
TEST(WorldTest, ArmBasePlacesTheArmAsAMovedModelDoes) {
  const testing::PandaLikeArm panda;
  const Eigen::Vector3d translation(0.35, 0.15, -0.05);
  const Eigen::Vector3d rpy_deg(10.0, -20.0, 35.0);
  std::string text;
  {
    std::ifstream in(panda.mjcf());
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string root = "<body name=\"panda_link0\">";
  const std::size_t at = text.find(root);
  ASSERT_NE(at, std::string::npos);
  std::ostringstream wrapper;
  wrapper.precision(17);
  wrapper << "<body pos=\"" << translation.x() << ' ' << translation.y() << ' ' << translation.z()
          << "\" xyaxes=\"" << XyAxes('z', rpy_deg.z()) << "\"><body xyaxes=\""
          << XyAxes('y', rpy_deg.y()) << "\"><body xyaxes=\"" << XyAxes('x', rpy_deg.x()) << "\">";
  text.insert(at, wrapper.str());
  const std::size_t end = text.find("</worldbody>");
  ASSERT_NE(end, std::string::npos);
  text.insert(end, "</body></body></body>");
  const std::string moved_path =
      (std::filesystem::path(panda.mjcf()).parent_path() / "panda_like_moved.xml").string();
  std::ofstream(moved_path) << text;

  WorldOptions options = panda.In(testing::ThesisWorldOptions());
  options.arm_base.translation = translation;
  options.arm_base.rpy_deg = rpy_deg;
  const World placed(options);
  options.arm_base = ArmBaseOptions{};
  options.arm_path = moved_path;
  const World moved(options);
  WorldState placed_state(placed);
  WorldState moved_state(moved);
  for (int trial = 0; trial < 4; ++trial) {
    JointVector q = placed.home();
    for (int i = 0; i < placed.arm_dof(); ++i) q[i] += 0.2 * trial * (i % 2 == 0 ? 1.0 : -1.0);
    placed_state.SetJointPositions(placed, q);
    moved_state.SetJointPositions(moved, q);
    const Eigen::Isometry3d camera = placed_state.CameraPose(placed);
    const Eigen::Isometry3d expected = moved_state.CameraPose(moved);
    EXPECT_LT((camera.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12) << trial;
    for (int i = 1; i <= 7; ++i) {
      const std::string link = "panda_link" + std::to_string(i);
      const int a = mj_name2id(placed.model(), mjOBJ_BODY, link.c_str());
      const int b = mj_name2id(moved.model(), mjOBJ_BODY, link.c_str());
      ASSERT_GE(a, 0);
      ASSERT_GE(b, 0);
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(placed_state.data()->xpos[3 * a + k], moved_state.data()->xpos[3 * b + k],
                    1e-12)
            << link;
      }
    }
  }
}

TEST(WorldTest, SwappedInSixJointArmKeepsTheScenesHome) {
  WorldOptions options = testing::ThesisWorldOptions();
  const World own(options);
  options.arm_path = testing::SourcePath("models/ur10e/ur10e.xml");
  const World swapped(options);
  EXPECT_EQ(swapped.arm_dof(), 6);
  EXPECT_EQ(swapped.home(), own.home());
  EXPECT_EQ(swapped.model()->nbody, own.model()->nbody);
}

TEST(WorldTest, ArmSwapErrorsNameTheSpecFileAndField) {
  WorldOptions options = testing::ThesisWorldOptions();
  options.spec_file = "run.yaml";
  options.arm_path = "/no/such/arm.xml";
  EXPECT_EQ(LoadError(options), "run.yaml: arm: cannot read /no/such/arm.xml");
  // Not an arm: MuJoCo's message, one line.
  options.arm_path = testing::SourcePath("tests/data/urdf/valid_6r.urdf");
  EXPECT_THAT(LoadError(options), HasSubstr("run.yaml: arm: the scene "));
  EXPECT_THAT(LoadError(options), HasSubstr("MuJoCo cannot load the scene: "));
  EXPECT_EQ(LoadError(options).find('\n'), std::string::npos);
  // A scene that includes no arm cannot take another.
  options.scene_path = testing::SourcePath("models/ur10e/ur10e.xml");
  options.arm_path = testing::SourcePath("models/ur10e/ur10e.xml");
  EXPECT_THAT(LoadError(options), HasSubstr("run.yaml: arm: the scene "));
  EXPECT_THAT(LoadError(options), HasSubstr("it has 0"));
}

// It was blamed on camera.name and the scene, never on the arm that lacks the camera.
TEST(WorldTest, AnArmWithoutTheWristCameraIsBlamedOnTheArmWithWhatToAdd) {
  std::ifstream in(testing::SourcePath("models/ur10e/ur10e.xml"));
  std::string arm((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string camera = "<camera name=\"wrist_camera\"";
  ASSERT_NE(arm.find(camera), std::string::npos);
  arm.replace(arm.find(camera), camera.size(), "<camera name=\"lens\"");
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("pvsim_arm_without_camera_" + std::to_string(::getpid()) + ".xml"))
                               .string();
  std::ofstream(path) << arm;
  WorldOptions options = testing::ThesisWorldOptions();
  options.spec_file = "run.yaml";
  options.arm_path = path;
  EXPECT_EQ(LoadError(options),
            "run.yaml: arm: " + path +
                " has no camera 'wrist_camera' (the scene with it has: outside, lens); add <camera "
                "name=\"wrist_camera\" quat=\"0 1 0 0\"/> to its tool body, looking along the "
                "tool's z axis, as pvsim import-urdf writes it");
  options.camera.name = "lens";  // the camera the arm has
  EXPECT_EQ(LoadError(options), "no error");
  options.camera.name = "eye";  // a name the user chose: their camera.name is named
  EXPECT_THAT(LoadError(options), HasSubstr("run.yaml: camera.name: no camera 'eye'"));
  std::filesystem::remove(path);
}

// MuJoCo reads the meshes an arm names itself: a loop of symbolic links said "resource not
// found", and a mesh had no size cap (MuJoCo read a 257 MiB file whole before refusing it).
TEST(WorldTest, AMeshAnArmNamesIsCheckedBeforeMujocoReadsIt) {
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("pvsim_arm_meshes_" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder / "meshes");
  std::ifstream in(testing::SourcePath("models/ur10e/ur10e.xml"));
  std::string arm((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t model = arm.find('>', arm.find("<mujoco")) + 1;
  arm.insert(model, "\n  <compiler meshdir=\"meshes\"/>\n  <!-- <mesh file=\"commented.stl\"/> -->"
                    "\n  <asset><mesh name=\"extra\" file=\"extra.stl\"/></asset>");
  std::ofstream(folder / "arm.xml") << arm;
  WorldOptions options = testing::ThesisWorldOptions();
  options.spec_file = "run.yaml";
  options.arm_path = (folder / "arm.xml").string();
  const std::string mesh = (folder / "meshes" / "extra.stl").string();
  std::filesystem::create_symlink("extra.stl", mesh);  // a loop of one link
  EXPECT_EQ(LoadError(options), "run.yaml: arm: " + mesh +
                                    " (an asset of the MJCF) is a loop of symbolic links");
  std::filesystem::remove(mesh);
  { std::ofstream create(mesh); }
  std::filesystem::resize_file(mesh, (std::uintmax_t{256} << 20) + 1);  // sparse
  EXPECT_EQ(LoadError(options),
            "run.yaml: arm: " + mesh + " (an asset of the MJCF) is larger than 256 MiB");
  std::filesystem::remove(mesh);
  std::filesystem::create_directory(mesh);
  EXPECT_EQ(LoadError(options),
            "run.yaml: arm: " + mesh + " (an asset of the MJCF) is not a regular file");
  std::filesystem::remove_all(folder);
}

TEST(WorldTest, ArmHomeReplacesTheScenesHomeWithinTheLimits) {
  WorldOptions options = testing::ThesisWorldOptions();
  options.spec_file = "run.yaml";
  options.arm_home = {0.1, -1.5, 2.0, -2.0, -1.5, 1.0};
  const World world(options);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(world.home()[i], options.arm_home[i]);
  options.arm_home = {0.1, -1.5, 2.0};
  EXPECT_EQ(LoadError(options),
            "run.yaml: arm_home: expected 6 values (one per arm joint, rad), got 3");
  options.arm_home = {0.1, -1.5, 2.0, -2.0, -1.5, 100.0};
  EXPECT_THAT(LoadError(options), HasSubstr("run.yaml: arm_home: value 5 (100 rad) is outside"));
}

/// A scene of `joints` hinges in a chain, the wrist camera on the last link, and a target.
std::string ChainScene(int joints) {
  std::string bodies;
  for (int j = 0; j < joints; ++j) {
    bodies += "<body pos=\"0 0 0.1\"><joint name=\"j" + std::to_string(j) +
              "\" axis=\"0 1 0\" range=\"-1 1\"/><geom size=\"0.02\" mass=\"1\"/>";
  }
  bodies += "<camera name=\"wrist_camera\"/>";
  for (int j = 0; j < joints; ++j) bodies += "</body>";
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("pvsim_chain_" + std::to_string(::getpid()) + "_" +
                             std::to_string(joints) + ".xml"))
                               .string();
  std::ofstream(path) << "<mujoco><compiler autolimits=\"true\"/><worldbody>" << bodies
                      << "<body name=\"target\"><geom type=\"plane\" size=\"0.3 0.2 "
                         "0.01\"/></body></worldbody></mujoco>";
  return path;
}

TEST(WorldTest, ArmsOfSixToTwelveJointsLoadAndOthersAreRefused) {
  WorldOptions options = testing::ThesisWorldOptions();
  options.target.texture.clear();
  for (const int joints : {5, 6, 9, 12, 13}) {
    options.scene_path = ChainScene(joints);
    const std::string error = LoadError(options);
    if (joints >= kMinArmDof && joints <= kMaxArmDof) {
      EXPECT_EQ(error, "no error") << joints;
      EXPECT_EQ(World(options).arm_dof(), joints);
    } else {
      EXPECT_EQ(error, options.scene_path +
                           ": arm: the servo loop drives arms of 6 to 12 hinge joints, found " +
                           std::to_string(joints));
    }
    std::filesystem::remove(options.scene_path);
  }
}

TEST(WorldTest, UnknownCameraNamesFieldAndChoices) {
  WorldOptions options = testing::ThesisWorldOptions();
  options.camera.name = "nope";
  options.spec_file = "run.yaml";
  EXPECT_THAT(LoadError(options), HasSubstr("run.yaml: camera.name: no camera 'nope'"));
  EXPECT_THAT(LoadError(options), HasSubstr("wrist_camera"));
}

TEST(WorldTest, ImageLargerThanOffscreenBufferIsAnError) {
  WorldOptions options = testing::ThesisWorldOptions();
  options.camera.width = 640;
  options.spec_file = "run.yaml";
  EXPECT_THAT(LoadError(options),
              HasSubstr("run.yaml: camera.width: 640×240 exceeds the off-screen buffer 320×240"));
  options.min_offscreen_width = 640;
  options.min_offscreen_height = 480;
  EXPECT_EQ(LoadError(options), "no error");
}

// The renderer's buffers are sized from the off-screen buffer: one beyond its cap is refused
// before they are allocated, naming the scene's attribute, or the caller's minimum.
TEST(WorldTest, AnOffscreenBufferBeyondTheRenderersCapIsRefused) {
  std::ifstream in(testing::SourcePath("scenes/ur10e_target.xml"));
  std::string scene((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string include = "../models/ur10e/ur10e.xml";
  ASSERT_NE(scene.find(include), std::string::npos);
  // MuJoCo reads an include relative to the scene's folder, even an absolute one.
  scene.replace(scene.find(include), include.size(),
                std::filesystem::relative(testing::SourcePath("models/ur10e/ur10e.xml"),
                                          std::filesystem::temp_directory_path())
                    .string());
  const std::string buffer = "offwidth=\"320\"";
  ASSERT_NE(scene.find(buffer), std::string::npos);
  scene.replace(scene.find(buffer), buffer.size(), "offwidth=\"5000\"");
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("pvsim_wide_scene_" + std::to_string(::getpid()) + ".xml"))
                               .string();
  std::ofstream(path) << scene;
  WorldOptions options = testing::ThesisWorldOptions();
  options.scene_path = path;
  EXPECT_EQ(LoadError(options), path + ": visual/global offwidth: the off-screen buffer 5000×240 px "
                                       "is larger than the renderer's 4096 px a side");
  std::filesystem::remove(path);
  options = testing::ThesisWorldOptions();
  options.min_offscreen_height = 4097;
  EXPECT_THAT(LoadError(options), HasSubstr("min_offscreen_width: an off-screen buffer of 0×4097 px"));
  options.min_offscreen_height = 4096;
  EXPECT_EQ(LoadError(options), "no error");
}

TEST(WorldTest, MissingTextureAndSceneAreNamed) {
  WorldOptions options = testing::ThesisWorldOptions();
  options.target.texture = "/nonexistent/texture.png";
  options.spec_file = "run.yaml";
  EXPECT_THAT(LoadError(options),
              HasSubstr("run.yaml: target.texture: file not found: /nonexistent/texture.png"));
  options = testing::ThesisWorldOptions();
  options.scene_path = "/nonexistent/scene.xml";
  EXPECT_THAT(LoadError(options), HasSubstr("/nonexistent/scene.xml: scene file not found"));
}

// The size is read from the image's header before it is decoded: a PNG of a few bytes may claim
// 30000 x 30000 pixels (2.7 GB decoded); a 100000 x 100000 header made OpenCV assert.
TEST(WorldTest, ATextureLargerThanItsCapOrNotAnImageIsOneLineNamingTheKey) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("pvsim_texture_" + std::to_string(::getpid()) + ".png"))
                               .string();
  WorldOptions options = testing::ThesisWorldOptions();
  options.spec_file = "run.yaml";
  options.target.texture = path;
  for (const std::uint32_t side : {30000u, 100000u}) {
    std::string header("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
    for (int repeat = 0; repeat < 2; ++repeat) {
      for (int shift = 24; shift >= 0; shift -= 8) header += static_cast<char>(side >> shift & 0xFF);
    }
    std::ofstream(path, std::ios::binary) << header << std::string("\x08\x02\0\0\0", 5);
    const std::string text = std::to_string(side);
    EXPECT_EQ(LoadError(options), "run.yaml: target.texture: " + path + " is " + text + "x" + text +
                                      " px, at most 8192 on each side");
  }
  std::ofstream(path, std::ios::binary) << "GIF89a not a texture pvsim reads";
  EXPECT_EQ(LoadError(options), "run.yaml: target.texture: not a PNG or JPEG image: " + path);
  std::filesystem::remove(path);
}

// libpng's own handler printed "libpng error: ..." on stderr before pvsim's refusal, and OpenCV
// read a JPEG cut short as grey where the file ended.
TEST(WorldTest, ACutOrCorruptImageIsOneLineNamingTheKeyAndNothingElseIsPrinted) {
  const std::string source = PVSIM_SOURCE_DIR "/textures/chelsea.png";
  std::ifstream in(source, std::ios::binary);
  const std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(png.size(), 30000u);
  std::string corrupt = png;
  corrupt[png.size() / 2] = static_cast<char>(corrupt[png.size() / 2] ^ 0x5A);
  const std::string jpeg("\xFF\xD8\xFF\xC0\0\x0B\x08\0\x10\0\x10\x01\x01\x11\0\xFF\xDA\0\x08"
                         "\x01\x01\0\0\x3F\0\x12\x34",
                         27);
  struct Case {
    std::string name, bytes, problem;
  };
  const std::vector<Case> cases = {
      {"cut.png", png.substr(0, 20000), "not a readable PNG: PATH (the file ends inside the image)"},
      {"corrupt.png", corrupt, "not a readable PNG: PATH (IDAT: CRC error)"},
      {"cut.jpg", jpeg, "not a readable JPEG: PATH (the file ends before the image's end marker)"},
  };
  WorldOptions options = testing::ThesisWorldOptions();
  options.spec_file = "run.yaml";
  for (const Case& kind : cases) {
    SCOPED_TRACE(kind.name);
    const std::string path = (std::filesystem::temp_directory_path() /
                              ("pvsim_texture_" + std::to_string(::getpid()) + kind.name))
                                 .string();
    std::ofstream(path, std::ios::binary) << kind.bytes;
    options.target.texture = path;
    std::string problem = kind.problem;
    problem.replace(problem.find("PATH"), 4, path);
    ::testing::internal::CaptureStderr();
    const std::string error = LoadError(options);
    const std::string printed = ::testing::internal::GetCapturedStderr();
    std::filesystem::remove(path);
    EXPECT_EQ(error, "run.yaml: target.texture: " + problem);
    EXPECT_EQ(printed, "");
  }
}

TEST(WorldTest, UnknownLightListsTheLights) {
  const World world(testing::ThesisWorldOptions());
  try {
    world.FindLight("sun", "lighting.changes[0].light");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("lighting.changes[0].light: no light 'sun' (lights: key, fill, spot"));
  }
}

TEST(WorldTest, CameraPoseFollowsComputerVisionConvention) {
  const World world(testing::ThesisWorldOptions());
  WorldState state(world);
  const Eigen::Isometry3d pose = state.CameraPose(world);
  const mjData* d = state.data();
  const int cam = world.camera_id();
  // MuJoCo's camera looks along its −z with y up: CV z = −mj z, CV y = −mj y, CV x = mj x.
  const Eigen::Vector3d mj_x(d->cam_xmat[9 * cam + 0], d->cam_xmat[9 * cam + 3],
                             d->cam_xmat[9 * cam + 6]);
  const Eigen::Vector3d mj_y(d->cam_xmat[9 * cam + 1], d->cam_xmat[9 * cam + 4],
                             d->cam_xmat[9 * cam + 7]);
  const Eigen::Vector3d mj_z(d->cam_xmat[9 * cam + 2], d->cam_xmat[9 * cam + 5],
                             d->cam_xmat[9 * cam + 8]);
  EXPECT_LT((pose.linear().col(0) - mj_x).norm(), 1e-15);
  EXPECT_LT((pose.linear().col(1) + mj_y).norm(), 1e-15);
  EXPECT_LT((pose.linear().col(2) + mj_z).norm(), 1e-15);
  EXPECT_NEAR(pose.linear().determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace pvsim::world
