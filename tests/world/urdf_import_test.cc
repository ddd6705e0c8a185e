// Tests of the URDF importer: drift of the committed MJCF, URDF ↔ MuJoCo kinematics, the camera
// mount, the servos under gravity, and the one-line errors for bad URDFs (library and CLI).
#include "world/urdf_import.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <sys/wait.h>
#include <unistd.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"

namespace pvsim::world {
namespace {

namespace fs = std::filesystem;

constexpr char kUrdf[] = "models/ur10e/ur10e.urdf";
constexpr char kMjcf[] = "models/ur10e/ur10e.xml";
constexpr char kRegenerate[] =
    "pvsim import-urdf models/ur10e/ur10e.urdf --tool tool0 --out models/ur10e/ur10e.xml";

std::string SourcePath(const std::string& relative) {
  return std::string(PVSIM_SOURCE_DIR) + "/" + relative;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

UrdfImportOptions DefaultOptions() {
  UrdfImportOptions options;
  options.tool_link = "tool0";
  return options;
}

/// A fresh directory under the system's temporary directory, removed with the fixture.
class TemporaryDirectory {
 public:
  TemporaryDirectory()
      : path_(fs::temp_directory_path() /
              ("pvsim_urdf_import_test_" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~TemporaryDirectory() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

std::unique_ptr<mjModel, ModelDeleter> LoadMjcf(const std::string& path) {
  char error[1024] = "";
  mjModel* model = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  EXPECT_NE(model, nullptr) << path << ": " << error;
  return std::unique_ptr<mjModel, ModelDeleter>(model);
}

/// The URDF's serial chain, root to tool, composed only from urdfdom's joint origins and axes.
class UrdfChain {
 public:
  UrdfChain(const std::string& path, const std::string& tool) : model_(urdf::parseURDFFile(path)) {
    PVSIM_THROW_UNLESS(model_ != nullptr, path);
    for (urdf::LinkConstSharedPtr link = model_->getLink(tool); link && link->parent_joint;
         link = link->getParent()) {
      joints_.insert(joints_.begin(), link->parent_joint);
    }
  }

  /// Names and limits of the movable joints, root to tool.
  std::vector<urdf::JointConstSharedPtr> MovableJoints() const {
    std::vector<urdf::JointConstSharedPtr> movable;
    for (const auto& joint : joints_) {
      if (joint->type != urdf::Joint::FIXED) movable.push_back(joint);
    }
    return movable;
  }

  /// Pose of every link after each joint (by child link name) for the movable-joint angles q (rad).
  std::vector<std::pair<std::string, Eigen::Isometry3d>> LinkPoses(
      const std::vector<double>& q) const {
    std::vector<std::pair<std::string, Eigen::Isometry3d>> poses;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    size_t k = 0;
    for (const auto& joint : joints_) {
      const urdf::Pose& origin = joint->parent_to_joint_origin_transform;
      Eigen::Isometry3d O = Eigen::Isometry3d::Identity();
      O.linear() = Eigen::Quaterniond(origin.rotation.w, origin.rotation.x, origin.rotation.y,
                                      origin.rotation.z)
                       .toRotationMatrix();
      O.translation() = Eigen::Vector3d(origin.position.x, origin.position.y, origin.position.z);
      T = T * O;
      if (joint->type != urdf::Joint::FIXED) {
        const Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
        T = T * Eigen::AngleAxisd(q[k++], axis.normalized());
      }
      poses.emplace_back(joint->child_link_name, T);
    }
    return poses;
  }

 private:
  urdf::ModelInterfaceSharedPtr model_;
  std::vector<urdf::JointConstSharedPtr> joints_;  // root to tool
};

Eigen::Matrix3d BodyRotation(const mjData* d, int body) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * body);
}

TEST(UrdfImportTest, CommittedMjcfMatchesRegeneration) {
  const ImportedArm arm = ImportUrdf(SourcePath(kUrdf), DefaultOptions());
  const std::string committed = ReadText(SourcePath(kMjcf));
  EXPECT_TRUE(arm.mjcf == committed)
      << kMjcf << " differs from what the importer generates from " << kUrdf
      << "; regenerate it from the repository root with: " << kRegenerate;
}

TEST(UrdfImportTest, ReadsTheUr10eChainAndLimits) {
  const ImportedArm arm = ImportUrdf(SourcePath(kUrdf), DefaultOptions());
  EXPECT_EQ(arm.root_link, "base_link");
  EXPECT_EQ(arm.tool_link, "tool0");
  const std::vector<std::string> names = {"shoulder_pan_joint", "shoulder_lift_joint",
                                          "elbow_joint",        "wrist_1_joint",
                                          "wrist_2_joint",      "wrist_3_joint"};
  const std::vector<double> efforts = {330, 330, 150, 56, 56, 56};
  for (int i = 0; i < kImportedArmJoints; ++i) {
    const ImportedJoint& joint = arm.joints[i];
    EXPECT_EQ(joint.name, names[i]);
    EXPECT_EQ(joint.effort, efforts[i]);
    EXPECT_NEAR(joint.velocity, (i < 2 ? 120.0 : 180.0) * M_PI / 180.0, 1e-15);
    EXPECT_NEAR(joint.upper, i == 2 ? M_PI : 2.0 * M_PI, 1e-15);
    EXPECT_EQ(joint.lower, -joint.upper);
    EXPECT_GT(joint.nominal_inertia, joint.armature);
    // 10 Hz, critically damped at the nominal inertia (4 significant digits).
    const double omega = 2.0 * M_PI * 10.0;
    EXPECT_NEAR(joint.kp, joint.nominal_inertia * omega * omega, 1e-3 * joint.kp);
    EXPECT_NEAR(joint.kv, 2.0 * joint.nominal_inertia * omega, 1e-3 * joint.kv);
  }
}

TEST(UrdfImportTest, ToolPoseMatchesUrdfdomAt200RandomConfigurations) {
  const UrdfChain chain(SourcePath(kUrdf), "tool0");
  const auto model = LoadMjcf(SourcePath(kMjcf));
  ASSERT_NE(model, nullptr);
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model.get()));
  const std::vector<urdf::JointConstSharedPtr> joints = chain.MovableJoints();
  ASSERT_EQ(joints.size(), 6u);
  std::mt19937 rng(20240611);
  double worst_position = 0.0;
  double worst_rotation = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> q;
    for (const auto& joint : joints) {
      q.push_back(
          std::uniform_real_distribution<double>(joint->limits->lower, joint->limits->upper)(rng));
      const int id = mj_name2id(model.get(), mjOBJ_JOINT, joint->name.c_str());
      ASSERT_GE(id, 0) << joint->name;
      data->qpos[model->jnt_qposadr[id]] = q.back();
    }
    mj_kinematics(model.get(), data.get());
    for (const auto& [link, T] : chain.LinkPoses(q)) {
      const int body = mj_name2id(model.get(), mjOBJ_BODY, link.c_str());
      ASSERT_GE(body, 0) << link;
      const Eigen::Vector3d p_mj(data->xpos + 3 * body);
      const Eigen::Quaterniond q_mj(data->xquat[4 * body], data->xquat[4 * body + 1],
                                    data->xquat[4 * body + 2], data->xquat[4 * body + 3]);
      const double position_error = (p_mj - T.translation()).norm();
      const double rotation_error =
          Eigen::AngleAxisd(Eigen::Quaterniond(T.linear()).inverse() * q_mj).angle();
      worst_position = std::max(worst_position, position_error);
      worst_rotation =
          std::max(worst_rotation, std::min(rotation_error, 2.0 * M_PI - rotation_error));
    }
  }
  std::printf("worst over 200 configurations and every link: %.3g m, %.3g rad\n", worst_position,
              worst_rotation);
  EXPECT_LE(worst_position, 1e-9);
  EXPECT_LE(worst_rotation, 1e-9);
}

TEST(UrdfImportTest, ReachIsAtLeast1200mm) {
  const auto model = LoadMjcf(SourcePath(kMjcf));
  ASSERT_NE(model, nullptr);
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model.get()));
  mj_kinematics(model.get(), data.get());  // q = 0: the arm stretched out horizontally
  const int shoulder = mj_name2id(model.get(), mjOBJ_BODY, "upper_arm_link");
  const int tool = mj_name2id(model.get(), mjOBJ_BODY, "tool0");
  const double reach =
      (Eigen::Vector3d(data->xpos + 3 * tool) - Eigen::Vector3d(data->xpos + 3 * shoulder)).norm();
  EXPECT_GE(reach, 1.2);
  EXPECT_LE(reach, 1.35);
}

/// Checks the camera, the site and the tool body for the mount (p, R_tool_cv) at a few
/// configurations.
void ExpectCameraOnMount(const mjModel* m, const Eigen::Vector3d& p,
                         const Eigen::Matrix3d& R_tool_cv) {
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(m));
  const int camera = mj_name2id(m, mjOBJ_CAMERA, "wrist_camera");
  const int site = mj_name2id(m, mjOBJ_SITE, "wrist_camera_optical_centre");
  const int tool = mj_name2id(m, mjOBJ_BODY, "tool0");
  ASSERT_GE(camera, 0);
  ASSERT_GE(site, 0);
  ASSERT_GE(tool, 0);
  EXPECT_EQ(m->cam_bodyid[camera], tool);
  EXPECT_EQ(m->site_bodyid[site], tool);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 10; ++trial) {
    for (int j = 0; j < m->njnt; ++j) {
      data->qpos[m->jnt_qposadr[j]] = std::uniform_real_distribution<double>(-3.0, 3.0)(rng);
    }
    mj_kinematics(m, data.get());
    mj_camlight(m, data.get());
    const Eigen::Matrix3d R_w_tool = BodyRotation(data.get(), tool);
    const Eigen::Vector3d p_w_tool(data->xpos + 3 * tool);
    const Eigen::Matrix3d R_w_mjcam =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->cam_xmat + 9 * camera);
    const Eigen::Matrix3d R_w_cv = R_w_mjcam * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    const Eigen::Matrix3d R_w_site =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->site_xmat + 9 * site);
    EXPECT_LE((R_w_cv - R_w_tool * R_tool_cv).norm(), 1e-12);
    EXPECT_LE((R_w_site - R_w_cv).norm(), 1e-12);
    const Eigen::Vector3d centre = p_w_tool + R_w_tool * p;
    EXPECT_LE((Eigen::Vector3d(data->cam_xpos + 3 * camera) - centre).norm(), 1e-12);
    EXPECT_LE((Eigen::Vector3d(data->site_xpos + 3 * site) - centre).norm(), 1e-12);
  }
}

TEST(UrdfImportTest, CameraLooksAlongTheApproachAxisFromTheDefaultMount) {
  const auto model = LoadMjcf(SourcePath(kMjcf));
  ASSERT_NE(model, nullptr);
  // Default mount: 5 cm out along tool0's +z, CV axes = tool axes, so the optical axis is the
  // approach axis.
  ExpectCameraOnMount(model.get(), Eigen::Vector3d(0.0, 0.0, 0.05), Eigen::Matrix3d::Identity());
}

TEST(UrdfImportTest, CameraFollowsAnArbitraryMount) {
  TemporaryDirectory directory;
  UrdfImportOptions options = DefaultOptions();
  options.camera_position = Eigen::Vector3d(0.03, -0.04, 0.06);
  options.camera_rpy = Eigen::Vector3d(0.1, -0.2, 0.3);
  WriteImportedArm(ImportUrdf(SourcePath(kUrdf), options), directory.File("arm.xml"));
  const auto model = LoadMjcf(directory.File("arm.xml"));
  ASSERT_NE(model, nullptr);
  const Eigen::Matrix3d R_tool_cv = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                                     Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
                                        .toRotationMatrix();
  ExpectCameraOnMount(model.get(), options.camera_position, R_tool_cv);
}

/// Holds random poses under gravity, then steps every joint by 0.05 rad: the servos must hold,
/// settle back to the same gravity offset without ringing, and stay well damped (peak beyond the
/// final value < 25 %).
void ExpectServosSettle(int integrator, double timestep, int configurations) {
  const auto model = LoadMjcf(SourcePath(kMjcf));
  ASSERT_NE(model, nullptr);
  model->opt.integrator = integrator;
  model->opt.timestep = timestep;
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model.get()));
  constexpr double kStep = 0.05;  // rad
  const int steps_per_second = static_cast<int>(std::lround(1.0 / timestep));
  std::mt19937 rng(31);
  for (int trial = 0; trial < configurations; ++trial) {
    mj_resetData(model.get(), data.get());
    double q0[6];
    for (int j = 0; j < 6; ++j) {
      const double bound = j == 2 ? 2.8 : M_PI;
      q0[j] = std::uniform_real_distribution<double>(-bound, bound)(rng);
      data->qpos[model->jnt_qposadr[j]] = q0[j];
      data->ctrl[j] = q0[j];
    }
    for (int step = 0; step < steps_per_second; ++step) mj_step(model.get(), data.get());
    double hold_error[6];
    for (int j = 0; j < 6; ++j) {
      hold_error[j] = data->qpos[model->jnt_qposadr[j]] - q0[j];
      EXPECT_LT(std::abs(hold_error[j]), 1e-2) << "trial " << trial << " joint " << j;
      data->ctrl[j] = q0[j] + kStep;
    }
    double peak[6] = {-1e9, -1e9, -1e9, -1e9, -1e9, -1e9};
    for (int step = 0; step < steps_per_second; ++step) {
      mj_step(model.get(), data.get());
      for (int j = 0; j < 6; ++j)
        peak[j] = std::max(peak[j], data->qpos[model->jnt_qposadr[j]] - q0[j]);
    }
    for (int j = 0; j < 6; ++j) {
      const double final_value = data->qpos[model->jnt_qposadr[j]] - q0[j];
      EXPECT_NEAR(final_value - hold_error[j], kStep, 1e-3) << "trial " << trial << " joint " << j;
      EXPECT_LT(std::abs(data->qvel[model->jnt_dofadr[j]]), 1e-2)
          << "trial " << trial << " joint " << j;
      EXPECT_LT(peak[j] - final_value, 0.25 * kStep) << "trial " << trial << " joint " << j;
    }
  }
}

// The scene's integrator: implicit handles the servos' velocity gain at MuJoCo's 2 ms step in every
// pose.
TEST(UrdfImportTest, ServosSettleWithImplicitIntegratorAt2ms) {
  ExpectServosSettle(mjINT_IMPLICIT, 0.002, 20);
}

// Semi-implicit Euler needs a shorter step: folded poses cut the shoulder-pan inertia ~10 times.
TEST(UrdfImportTest, ServosSettleWithEulerIntegratorAtHalfAMillisecond) {
  ExpectServosSettle(mjINT_EULER, 0.0005, 5);
}

TEST(UrdfImportTest, FormatsNumbersExactlyAndShortly) {
  EXPECT_EQ(FormatExactNumber(0.1807), "0.1807");
  EXPECT_EQ(FormatExactNumber(330.0), "330");
  EXPECT_EQ(FormatExactNumber(-0.0), "0");
  for (double x : {M_PI, 1.0 / 3.0, -2.0943951023931953, 6.123233995736766e-17}) {
    EXPECT_EQ(std::strtod(FormatExactNumber(x).c_str(), nullptr), x);
  }
}

TEST(UrdfImportTest, RejectsAMissingToolLinkAndBadOptions) {
  UrdfImportOptions options = DefaultOptions();
  options.tool_link = "camera_link";
  try {
    ImportUrdf(SourcePath(kUrdf), options);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tool link camera_link: no such link (links: base_link"),
              std::string::npos)
        << e.what();
  }
  options = DefaultOptions();
  options.armature = {0.5, 0.5, 0.3, 0.1, 0.1};
  try {
    ImportUrdf(SourcePath(kUrdf), options);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "command line: --armature: expected 6 values, got 5");
  }
}

TEST(UrdfImportTest, AcceptsTheMinimalValidArm) {
  const ImportedArm arm = ImportUrdf(SourcePath("tests/data/urdf/valid_6r.urdf"), DefaultOptions());
  EXPECT_EQ(arm.joints[5].name, "wrist_3_joint");
  EXPECT_NE(arm.mjcf.find("<camera name=\"wrist_camera\""), std::string::npos);
}

struct BadUrdf {
  std::string file;      // under tests/data/urdf/
  std::string expected;  // text the one-line message must contain after "<path>: "
};

void PrintTo(const BadUrdf& bad, std::ostream* out) { *out << bad.file; }

class BadUrdfTest : public ::testing::TestWithParam<BadUrdf> {};

TEST_P(BadUrdfTest, GivesOneLineNamingTheProblem) {
  const std::string path = SourcePath("tests/data/urdf/" + GetParam().file);
  try {
    ImportUrdf(path, DefaultOptions());
    ADD_FAILURE() << GetParam().file << ": no error";
  } catch (const InputError& e) {
    const std::string message = e.what();
    std::printf("%s\n", message.c_str());
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
    EXPECT_NE(message.find(GetParam().expected), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, BadUrdfTest,
    ::testing::Values(
        BadUrdf{"five_joints.urdf",
                "chain: 5 revolute or continuous joints from base_link to tool0, expected 6"},
        BadUrdf{"branch.urdf",
                "link upper_arm_link: branch (2 child joints: elbow_joint, upper_arm-sensor), "
                "expected one "
                "serial chain"},
        BadUrdf{"prismatic.urdf",
                "joint wrist_3_joint: prismatic joint, expected revolute or continuous"},
        BadUrdf{"missing_limits.urdf",
                "Joint [elbow_joint] is of type REVOLUTE but it does not specify limits"},
        BadUrdf{
            "continuous_without_limits.urdf",
            "joint wrist_3_joint: no <limit> element (effort and velocity limits are required)"},
        BadUrdf{"malformed.urdf", "xml: urdfdom could not parse it (returned no model)"},
        BadUrdf{"does_not_exist.urdf", "no such file"}),
    [](const ::testing::TestParamInfo<BadUrdf>& info) {
      std::string name = info.param.file.substr(0, info.param.file.find('.'));
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      return name;
    });

/// The pvsim binary when it has been built, else empty.
std::string PvsimBinary() {
  const std::string path = std::string(PVSIM_BINARY_DIR) + "/pvsim";
  return ::access(path.c_str(), X_OK) == 0 ? path : "";
}

/// Runs the command line, returning its exit code and putting its stderr lines in `lines`.
int RunCommand(const std::string& command_line, const std::string& stderr_path,
               std::vector<std::string>& lines) {
  const int status = std::system((command_line + " >/dev/null 2>" + stderr_path).c_str());
  std::istringstream text(ReadText(stderr_path));
  for (std::string line; std::getline(text, line);) lines.push_back(line);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST_P(BadUrdfTest, CliExitsWith2AndOneLine) {
  const std::string pvsim = PvsimBinary();
  if (pvsim.empty()) GTEST_SKIP() << "pvsim is not built";
  TemporaryDirectory directory;
  const std::string path = SourcePath("tests/data/urdf/" + GetParam().file);
  std::vector<std::string> lines;
  const int code =
      RunCommand(pvsim + " import-urdf " + path + " --tool tool0 --out " + directory.File("a.xml"),
                 directory.File("stderr.txt"), lines);
  EXPECT_EQ(code, 2);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find(GetParam().expected), std::string::npos) << lines[0];
  EXPECT_FALSE(fs::exists(directory.File("a.xml")));
}

TEST(UrdfImportCliTest, RegeneratesTheCommittedMjcf) {
  const std::string pvsim = PvsimBinary();
  if (pvsim.empty()) GTEST_SKIP() << "pvsim is not built";
  TemporaryDirectory directory;
  std::vector<std::string> lines;
  const int code = RunCommand(pvsim + " import-urdf " + SourcePath(kUrdf) + " --tool tool0 --out " +
                                  directory.File("ur10e.xml"),
                              directory.File("stderr.txt"), lines);
  EXPECT_EQ(code, 0);
  EXPECT_TRUE(lines.empty());
  EXPECT_TRUE(ReadText(directory.File("ur10e.xml")) == ReadText(SourcePath(kMjcf)))
      << "regenerate with: " << kRegenerate;
}

}  // namespace
}  // namespace pvsim::world
