// Tests of the URDF importer: drift of the committed MJCF, URDF ↔ MuJoCo kinematics, the camera
// mount, the servos under gravity, and the one-line errors for bad URDFs (library and CLI).
#include "import/urdf_import.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <sys/wait.h>
#include <unistd.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"

namespace pvsim::import {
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
      : path_(fs::temp_directory_path() / ("pvsim_urdf_import_test_" + std::to_string(::getpid()) +
                                           "_" + std::to_string(count_++))) {
    fs::create_directories(path_);
  }
  ~TemporaryDirectory() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  static inline int count_ = 0;  // several directories may live at once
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

/// The URDF's kinematics composed only from urdfdom's joint origins and axes: the movable joints
/// from the root to the tool, and the pose of every link.
class UrdfChain {
 public:
  UrdfChain(const std::string& path, const std::string& tool) : model_(urdf::parseURDFFile(path)) {
    PVSIM_THROW_UNLESS(model_ != nullptr, path);
    for (urdf::LinkConstSharedPtr link = model_->getLink(tool); link && link->parent_joint;
         link = link->getParent()) {
      if (link->parent_joint->type != urdf::Joint::FIXED) {
        movable_.insert(movable_.begin(), link->parent_joint);
      }
    }
  }

  /// Names and limits of the movable joints, root to tool.
  const std::vector<urdf::JointConstSharedPtr>& MovableJoints() const { return movable_; }

  /// Pose of every link but the root, for the movable-joint angles q (rad, root to tool).
  std::vector<std::pair<std::string, Eigen::Isometry3d>> LinkPoses(
      const std::vector<double>& q) const {
    std::map<std::string, double> angles;
    for (size_t k = 0; k < movable_.size(); ++k) angles[movable_[k]->name] = q[k];
    std::vector<urdf::LinkSharedPtr> links;
    model_->getLinks(links);
    std::vector<std::pair<std::string, Eigen::Isometry3d>> poses;
    for (const auto& link : links) {
      if (link->parent_joint) poses.emplace_back(link->name, Pose(*link, angles));
    }
    return poses;
  }

 private:
  Eigen::Isometry3d Pose(const urdf::Link& link, const std::map<std::string, double>& q) const {
    if (!link.parent_joint) return Eigen::Isometry3d::Identity();
    const urdf::Joint& joint = *link.parent_joint;
    const urdf::Pose& origin = joint.parent_to_joint_origin_transform;
    Eigen::Isometry3d O = Eigen::Isometry3d::Identity();
    O.linear() = Eigen::Quaterniond(origin.rotation.w, origin.rotation.x, origin.rotation.y,
                                    origin.rotation.z)
                     .toRotationMatrix();
    O.translation() = Eigen::Vector3d(origin.position.x, origin.position.y, origin.position.z);
    Eigen::Isometry3d T = Pose(*link.getParent(), q) * O;
    if (joint.type != urdf::Joint::FIXED) {
      const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
      T = T * Eigen::AngleAxisd(q.at(joint.name), axis.normalized());
    }
    return T;
  }

  urdf::ModelInterfaceSharedPtr model_;
  std::vector<urdf::JointConstSharedPtr> movable_;  // root to tool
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
  ASSERT_EQ(arm.joints.size(), 6u);
  for (int i = 0; i < 6; ++i) {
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

/// Sets 200 random configurations within the limits and compares every link's pose in MuJoCo
/// (the root link named "world" is MuJoCo's world) with urdfdom's composition.
void ExpectKinematicsMatchUrdfdom(const std::string& urdf_path, const mjModel* model) {
  const UrdfChain chain(urdf_path, "tool0");
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model));
  const std::vector<urdf::JointConstSharedPtr>& joints = chain.MovableJoints();
  ASSERT_GE(joints.size(), 6u);
  std::mt19937 rng(20240611);
  double worst_position = 0.0;
  double worst_rotation = 0.0;
  int bodies = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> q;
    for (const auto& joint : joints) {
      const bool continuous = joint->type == urdf::Joint::CONTINUOUS;
      q.push_back(
          std::uniform_real_distribution<double>(continuous ? -M_PI : joint->limits->lower,
                                                 continuous ? M_PI : joint->limits->upper)(rng));
      const int id = mj_name2id(model, mjOBJ_JOINT, joint->name.c_str());
      ASSERT_GE(id, 0) << joint->name;
      data->qpos[model->jnt_qposadr[id]] = q.back();
    }
    mj_kinematics(model, data.get());
    bodies = 0;
    for (const auto& [link, T] : chain.LinkPoses(q)) {
      const int body = mj_name2id(model, mjOBJ_BODY, link.c_str());
      ASSERT_GE(body, 0) << link;
      ++bodies;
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
  std::printf("%s: worst over 200 configurations and all %d links: %.3g m, %.3g rad\n",
              fs::path(urdf_path).filename().c_str(), bodies, worst_position, worst_rotation);
  EXPECT_LE(worst_position, 1e-9);
  EXPECT_LE(worst_rotation, 1e-9);
}

TEST(UrdfImportTest, ToolPoseMatchesUrdfdomAt200RandomConfigurations) {
  const auto model = LoadMjcf(SourcePath(kMjcf));
  ASSERT_NE(model, nullptr);
  ExpectKinematicsMatchUrdfdom(SourcePath(kUrdf), model.get());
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
    EXPECT_EQ(std::string(e.what()),
              "command line: --armature: expected 6 values (one per joint), got 5");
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
        BadUrdf{
            "five_joints.urdf",
            "chain: 5 revolute or continuous joints from base_link to tool0, expected at least 6; "
            "joints off this chain, prismatic ones too, are locked and not counted"},
        BadUrdf{"prismatic.urdf",
                "joint wrist_3_joint: prismatic joint on the chain from base_link to tool0, expected "
                "revolute or continuous (off the chain, prismatic joints are locked)"},
        BadUrdf{"missing_limits.urdf",
                "Joint [elbow_joint] is of type REVOLUTE but it does not specify limits"},
        BadUrdf{
            "continuous_without_limits.urdf",
            "joint wrist_3_joint: no <limit> element (effort and velocity limits are required)"},
        BadUrdf{"joint_loop.urdf",
                "link tool0: not connected to the root link base_link (its parent joints form a "
                "loop)"},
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

/// Runs `pvsim import-urdf URDF --tool tool0 --out DIR/a.xml`, expects exit 2 and nothing
/// written (neither a.xml nor a_meshes/), and returns the stderr lines.
std::vector<std::string> FailedCliImport(const std::string& pvsim, const std::string& urdf) {
  TemporaryDirectory directory;
  std::vector<std::string> lines;
  const int code =
      RunCommand(pvsim + " import-urdf " + urdf + " --tool tool0 --out " + directory.File("a.xml"),
                 directory.File("stderr.txt"), lines);
  EXPECT_EQ(code, 2);
  EXPECT_FALSE(fs::exists(directory.File("a.xml")));
  EXPECT_FALSE(fs::exists(directory.File("a_meshes")));
  return lines;
}

TEST_P(BadUrdfTest, CliExitsWith2AndOneLine) {
  const std::string pvsim = PvsimBinary();
  if (pvsim.empty()) GTEST_SKIP() << "pvsim is not built";
  const std::vector<std::string> lines =
      FailedCliImport(pvsim, SourcePath("tests/data/urdf/" + GetParam().file));
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find(GetParam().expected), std::string::npos) << lines[0];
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

// ---- Vendor-style descriptions: meshes, package:// and relative paths, side links, ignored tags

constexpr char kVendorPackage[] = "tests/data/urdf/ur5e_description";
constexpr int kVendorMeshLinks = 7;  // base_link_inertia and the six moving links

std::string VendorUrdf(const std::string& variant) {
  return SourcePath(kVendorPackage) + "/urdf/ur5e_" + variant + ".urdf";
}

/// Imports a vendor variant into directory/arm.xml and arm_meshes/ as the CLI would.
ImportedArm ImportVendorInto(const std::string& urdf_path, const TemporaryDirectory& directory,
                             UrdfImportOptions options = DefaultOptions()) {
  options.mesh_directory = "arm_meshes";
  ImportedArm arm = ImportUrdf(urdf_path, options);
  WriteImportedArm(arm, directory.File("arm.xml"));
  return arm;
}

int CountMeshGeoms(const mjModel* m, int group) {
  int count = 0;
  for (int g = 0; g < m->ngeom; ++g)
    count += m->geom_type[g] == mjGEOM_MESH && m->geom_group[g] == group;
  return count;
}

/// World-frame bounding box (min, max) of a mesh geom's vertices after mj_kinematics.
std::pair<Eigen::Vector3d, Eigen::Vector3d> MeshGeomBox(const mjModel* m, const mjData* d, int g) {
  const int mesh = m->geom_dataid[g];
  Eigen::Vector3d low = Eigen::Vector3d::Constant(1e9);
  Eigen::Vector3d high = Eigen::Vector3d::Constant(-1e9);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->geom_xmat + 9 * g);
  const Eigen::Vector3d p(d->geom_xpos + 3 * g);
  for (int v = 0; v < m->mesh_vertnum[mesh]; ++v) {
    const float* vertex = m->mesh_vert + 3 * (m->mesh_vertadr[mesh] + v);
    const Eigen::Vector3d w = p + R * Eigen::Vector3d(vertex[0], vertex[1], vertex[2]);
    low = low.cwiseMin(w);
    high = high.cwiseMax(w);
  }
  return {low, high};
}

class VendorUrdfTest : public ::testing::TestWithParam<std::string> {};

TEST_P(VendorUrdfTest, ImportsWithMeshesSideLinksAndIgnoredTags) {
  TemporaryDirectory directory;
  const ImportedArm arm = ImportVendorInto(VendorUrdf(GetParam()), directory);
  EXPECT_EQ(arm.root_link, "world");
  EXPECT_EQ(arm.joints[0].name, "shoulder_pan_joint");
  EXPECT_EQ(arm.joints[5].name, "wrist_3_joint");
  EXPECT_EQ(arm.meshes.size(), 2u * kVendorMeshLinks);  // one visual and one collision file each
  ASSERT_FALSE(arm.notes.empty());
  EXPECT_NE(arm.notes[0].find("ignored 2 <gazebo>, 1 <ros2_control>, 6 <transmission>"),
            std::string::npos)
      << arm.notes[0];
  // The continuous wrist joint gets the default range ±2π.
  EXPECT_TRUE(arm.joints[5].continuous);
  EXPECT_EQ(arm.joints[5].lower, -2.0 * M_PI);
  EXPECT_EQ(arm.joints[5].upper, 2.0 * M_PI);
  for (const ImportedMesh& mesh : arm.meshes) {
    EXPECT_EQ(mesh.path.rfind("arm_meshes/", 0), 0u) << mesh.path;
    EXPECT_TRUE(fs::is_regular_file(directory.File(mesh.path))) << mesh.path;
  }
  const auto model = LoadMjcf(directory.File("arm.xml"));
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(mj_name2id(model.get(), mjOBJ_BODY, "world"), 0);  // MuJoCo's own world body
  const int base = mj_name2id(model.get(), mjOBJ_BODY, "base");
  ASSERT_GE(base, 0);
  EXPECT_EQ(model->body_parentid[base], mj_name2id(model.get(), mjOBJ_BODY, "base_link"));
  EXPECT_EQ(CountMeshGeoms(model.get(), 2), kVendorMeshLinks);
  EXPECT_EQ(CountMeshGeoms(model.get(), 3), kVendorMeshLinks);
  for (int g = 0; g < model->ngeom; ++g) {
    if (model->geom_type[g] != mjGEOM_MESH) continue;
    const bool visual = model->geom_group[g] == 2;
    EXPECT_EQ(model->geom_contype[g], visual ? 0 : 2);
    EXPECT_EQ(model->geom_conaffinity[g], visual ? 0 : 1);
  }
  const int wrist_3 = mj_name2id(model.get(), mjOBJ_JOINT, "wrist_3_joint");
  EXPECT_TRUE(model->jnt_limited[wrist_3]);
  EXPECT_EQ(model->jnt_range[2 * wrist_3 + 1], 2.0 * M_PI);
}

TEST_P(VendorUrdfTest, EveryLinkPoseMatchesUrdfdomAt200RandomConfigurations) {
  TemporaryDirectory directory;
  ImportVendorInto(VendorUrdf(GetParam()), directory);
  const auto model = LoadMjcf(directory.File("arm.xml"));
  ASSERT_NE(model, nullptr);
  ExpectKinematicsMatchUrdfdom(VendorUrdf(GetParam()), model.get());
}

TEST_P(VendorUrdfTest, VisualMeshesMatchTheBinaryStlVariantInTheWorld) {
  // The STL variant's binary files are the reference: the COLLADA variant (millimetres, a node
  // translation, Z_UP) and the OBJ variant (one file in millimetres scaled by 0.001) must place the
  // same surfaces, to float precision.
  TemporaryDirectory directory;
  ImportVendorInto(VendorUrdf(GetParam()), directory);
  const auto model = LoadMjcf(directory.File("arm.xml"));
  TemporaryDirectory reference_directory;
  ImportVendorInto(VendorUrdf("stl"), reference_directory);
  const auto reference = LoadMjcf(reference_directory.File("arm.xml"));
  ASSERT_NE(model, nullptr);
  ASSERT_NE(reference, nullptr);
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(model.get()));
  std::unique_ptr<mjData, DataDeleter> reference_data(mj_makeData(reference.get()));
  mj_kinematics(model.get(), data.get());
  mj_kinematics(reference.get(), reference_data.get());
  int compared = 0;
  for (int g = 0; g < model->ngeom; ++g) {
    if (model->geom_type[g] != mjGEOM_MESH) continue;
    const char* name = mj_id2name(model.get(), mjOBJ_GEOM, g);
    const int r = mj_name2id(reference.get(), mjOBJ_GEOM, name);
    ASSERT_GE(r, 0) << name;
    const auto [low, high] = MeshGeomBox(model.get(), data.get(), g);
    const auto [reference_low, reference_high] =
        MeshGeomBox(reference.get(), reference_data.get(), r);
    EXPECT_LE((low - reference_low).norm(), 1e-5) << name;
    EXPECT_LE((high - reference_high).norm(), 1e-5) << name;
    EXPECT_GT((high - low).minCoeff(), 0.05) << name;  // a solid, not a point
    ++compared;
  }
  EXPECT_EQ(compared, 2 * kVendorMeshLinks);
}

INSTANTIATE_TEST_SUITE_P(Variants, VendorUrdfTest, ::testing::Values("dae", "obj", "stl"));

TEST(UrdfImportTest, MergesAZeroInertiaToolLinkIntoItsParent) {
  // The OBJ variant's tool0 carries <mass value="0"/> and a zero tensor, as some vendors write it.
  const ImportedArm arm = ImportUrdf(VendorUrdf("obj"), DefaultOptions());
  ASSERT_EQ(arm.notes.size(), 2u);
  EXPECT_NE(arm.notes[1].find("tool0 into flange"), std::string::npos) << arm.notes[1];
  const ImportedArm without = ImportUrdf(VendorUrdf("stl"), DefaultOptions());
  EXPECT_EQ(without.notes.size(), 1u);
}

/// A copy of the vendor package in a temporary folder, its URDF rewritten by `edit`.
class PackageCopy {
 public:
  PackageCopy() {
    fs::copy(SourcePath(kVendorPackage), root_.File("ur5e_description"),
             fs::copy_options::recursive);
  }
  std::string Folder() const { return root_.File("ur5e_description"); }
  std::string Parent() const { return root_.File(""); }
  /// Writes urdf/NAME from the `variant` URDF with `from` replaced by `to` (once), returns its
  /// path.
  std::string WriteUrdf(const std::string& name, const std::string& variant,
                        const std::string& from, const std::string& to) const {
    std::string text = ReadText(VendorUrdf(variant));
    const size_t at = text.find(from);
    PVSIM_THROW_UNLESS(at != std::string::npos, from);
    text.replace(at, from.size(), to);
    const std::string path = Folder() + "/urdf/" + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

 private:
  TemporaryDirectory root_;
};

std::string ImportError(const std::string& urdf_path, const UrdfImportOptions& options) {
  try {
    ImportUrdf(urdf_path, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(UrdfImportTest, FindsPackagesByOptionThenRosPackagePathThenPackageXmlAbove) {
  PackageCopy copy;
  // A URDF outside any package: package:// needs --package or ROS_PACKAGE_PATH.
  const std::string outside = copy.Parent() + "/outside.urdf";
  std::ofstream(outside, std::ios::binary) << ReadText(VendorUrdf("dae"));
  EXPECT_NE(ImportError(outside, DefaultOptions())
                .find(outside + ": link base_link_inertia: mesh package://ur5e_description/"
                                "meshes/visual/base.dae: package ur5e_description not found"),
            std::string::npos)
      << ImportError(outside, DefaultOptions());
  UrdfImportOptions by_option = DefaultOptions();
  by_option.packages.packages = {{"other", "/nonexistent"}, {"ur5e_description", copy.Folder()}};
  EXPECT_EQ(ImportUrdf(outside, by_option).meshes.size(), 2u * kVendorMeshLinks);
  UrdfImportOptions by_path = DefaultOptions();
  by_path.packages.ros_package_path = "/nonexistent:" + copy.Parent();
  EXPECT_EQ(ImportUrdf(outside, by_path).meshes.size(), 2u * kVendorMeshLinks);

  // --package wins over the package.xml above the URDF: the committed URDF, pointed at the copy
  // whose base.dae is gone, fails naming the copy's file.
  fs::remove(copy.Folder() + "/meshes/visual/base.dae");
  const std::string message = ImportError(VendorUrdf("dae"), by_option);
  EXPECT_NE(message.find("(" + copy.Folder() + "/meshes/visual/base.dae): no such file"),
            std::string::npos)
      << message;
  EXPECT_EQ(ImportUrdf(VendorUrdf("dae"), DefaultOptions()).meshes.size(), 2u * kVendorMeshLinks);
}

TEST(UrdfImportTest, ReadsFileUrls) {
  PackageCopy copy;
  const std::string stl = copy.Folder() + "/meshes/visual/base.stl";
  const std::string urdf = copy.WriteUrdf(
      "file_url.urdf", "stl", "package://ur5e_description/meshes/visual/base.stl", "file://" + stl);
  const ImportedArm arm = ImportUrdf(urdf, DefaultOptions());
  EXPECT_EQ(arm.meshes.front().bytes, ReadText(stl));
}

TEST(UrdfImportTest, AMeshUsedTwiceIsOneFileAndADifferentScaleAnother) {
  PackageCopy copy;
  const std::string collision = "../meshes/collision/shoulder.stl";
  std::string urdf =
      copy.WriteUrdf("shared.urdf", "stl", "../meshes/collision/wrist2.stl", collision);
  const ImportedArm arm = ImportUrdf(urdf, DefaultOptions());
  EXPECT_EQ(arm.meshes.size(), 2u * kVendorMeshLinks - 1);
  EXPECT_NE(arm.mjcf.find("name=\"wrist_2_link_collision_0\" type=\"mesh\" "
                          "mesh=\"shoulder_link_collision_0\""),
            std::string::npos);
  urdf = copy.WriteUrdf("scaled.urdf", "stl", "../meshes/collision/wrist2.stl",
                        collision + "\" scale=\"2 2 2");
  const ImportedArm scaled = ImportUrdf(urdf, DefaultOptions());
  EXPECT_EQ(scaled.meshes.size(), 2u * kVendorMeshLinks);
  EXPECT_NE(scaled.mjcf.find("<mesh name=\"wrist_2_link_collision_0\" "
                             "file=\"meshes/wrist_2_link_collision_0.stl\" scale=\"2 2 2\"/>"),
            std::string::npos)
      << scaled.mjcf;
}

struct BadMesh {
  std::string name;     // test name
  std::string address;  // replaces the base link's visual mesh address in the DAE variant
  std::string problem;  // expected after "link base_link_inertia: mesh ADDRESS"
};

void PrintTo(const BadMesh& bad, std::ostream* out) { *out << bad.name; }

class BadMeshTest : public ::testing::TestWithParam<BadMesh> {
 protected:
  /// The URDF with the bad address, next to the bad files it names.
  std::string WriteBadUrdf() const {
    const std::string visual = copy_.Folder() + "/meshes/visual/";
    std::ofstream(visual + "empty.stl", std::ios::binary).flush();
    std::string no_triangles(84, '\0');
    std::ofstream(visual + "no_triangles.stl", std::ios::binary) << no_triangles;
    std::ofstream(visual + "garbage.dae", std::ios::binary) << "this is not COLLADA\n";
    std::ofstream(visual + "no_faces.obj", std::ios::binary) << "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    fs::create_directories(visual + "folder.stl");
    fs::create_symlink("loop_b.stl", visual + "loop_a.stl");
    fs::create_symlink("loop_a.stl", visual + "loop_b.stl");
    return copy_.WriteUrdf("bad.urdf", "dae", "package://ur5e_description/meshes/visual/base.dae",
                           GetParam().address);
  }
  PackageCopy copy_;
};

TEST_P(BadMeshTest, GivesOneLineNamingTheUrdfTheLinkAndTheFile) {
  const std::string urdf = WriteBadUrdf();
  const std::string message = ImportError(urdf, DefaultOptions());
  std::printf("%s\n", message.c_str());
  EXPECT_EQ(message.rfind(urdf + ": link base_link_inertia: mesh " + GetParam().address, 0), 0u)
      << message;
  EXPECT_NE(message.find(GetParam().problem), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST_P(BadMeshTest, CliExitsWith2AndOneLineAndWritesNothing) {
  const std::string pvsim = PvsimBinary();
  if (pvsim.empty()) GTEST_SKIP() << "pvsim is not built";
  const std::string urdf = WriteBadUrdf();
  const std::vector<std::string> lines = FailedCliImport(pvsim, urdf);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find(urdf + ": link base_link_inertia: mesh " + GetParam().address),
            std::string::npos)
      << lines[0];
  EXPECT_NE(lines[0].find(GetParam().problem), std::string::npos) << lines[0];
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadMeshTest,
    ::testing::Values(
        BadMesh{"Missing", "package://ur5e_description/meshes/visual/missing.dae",
                "meshes/visual/missing.dae): no such file"},
        BadMesh{"Empty", "../meshes/visual/empty.stl", "empty.stl): the file is empty"},
        BadMesh{"NoTriangles", "../meshes/visual/no_triangles.stl",
                "no_triangles.stl): the mesh has no triangles"},
        BadMesh{"ObjWithoutFaces", "../meshes/visual/no_faces.obj", "no_faces.obj): "},
        BadMesh{"NotCollada", "../meshes/visual/garbage.dae",
                "garbage.dae): Assimp cannot read it"},
        BadMesh{"Folder", "../meshes/visual/folder.stl", "folder.stl): not a regular file"},
        BadMesh{"SymbolicLinkLoop", "../meshes/visual/loop_a.stl",
                "loop_a.stl): a loop of symbolic links"},
        BadMesh{"UnknownPackage", "package://no_such_package/meshes/base.stl",
                ": package no_such_package not found"},
        BadMesh{"MalformedPackageUrl", "package://ur5e_description",
                ": expected package://NAME/PATH"},
        BadMesh{"HttpUrl", "http://example.org/base.stl", ": unsupported address scheme http://"},
        BadMesh{"OtherFormat", "../meshes/visual/base.ply",
                "base.ply): unsupported mesh format '.ply' (STL, OBJ and COLLADA .dae are)"}),
    [](const ::testing::TestParamInfo<BadMesh>& info) { return info.param.name; });

TEST(UrdfImportTest, UnreadableMeshIsAnInputError) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads files whatever their mode";
  PackageCopy copy;
  const std::string mesh = copy.Folder() + "/meshes/visual/base.stl";
  fs::permissions(mesh, fs::perms::none);
  const std::string urdf = copy.WriteUrdf("unreadable.urdf", "stl", "ur5e_stl", "ur5e_stl");
  const std::string message = ImportError(urdf, DefaultOptions());
  EXPECT_NE(message.find("base.stl): cannot read it"), std::string::npos) << message;
}

// ---- Redundant arms

TEST(UrdfImportTest, ImportsASevenJointPandaLikeArmWithMatchingKinematics) {
  const std::string urdf = SourcePath("tests/data/urdf/panda_like.urdf");
  const ImportedArm arm = ImportUrdf(urdf, DefaultOptions());
  ASSERT_EQ(arm.joints.size(), 7u);
  EXPECT_EQ(arm.joints[6].name, "panda_joint7");
  EXPECT_EQ(arm.joints[3].upper, -0.0698);
  TemporaryDirectory directory;
  WriteImportedArm(arm, directory.File("panda.xml"));
  const auto model = LoadMjcf(directory.File("panda.xml"));
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->njnt, 7);
  EXPECT_EQ(model->nu, 7);
  ExpectKinematicsMatchUrdfdom(urdf, model.get());
  UrdfImportOptions options = DefaultOptions();
  options.armature = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  EXPECT_EQ(ImportError(urdf, options),
            "command line: --armature: expected 7 values (one per joint), got 6");
}

// ---- Issue 13's URDF robustness cases

TEST(UrdfImportTest, DeepNestingIsRefusedBeforeTinyXmlRecurses) {
  TemporaryDirectory directory;
  std::string text = "<robot name=\"deep\">";
  for (int i = 0; i < 100000; ++i) text += "<a>";
  for (int i = 0; i < 100000; ++i) text += "</a>";
  text += "</robot>";
  std::ofstream(directory.File("deep.urdf"), std::ios::binary) << text;
  EXPECT_EQ(ImportError(directory.File("deep.urdf"), DefaultOptions()),
            directory.File("deep.urdf") + ": xml: elements nest deeper than 200 levels");
}

/// Message of importing valid_6r.urdf with `geometry` as an extra visual of wrist_1_link.
std::string ErrorWithVisual(const std::string& geometry) {
  TemporaryDirectory directory;
  std::string text = ReadText(SourcePath("tests/data/urdf/valid_6r.urdf"));
  const std::string link = "<link name=\"wrist_1_link\">";
  text.replace(text.find(link), link.size(),
               link + "<visual><geometry>" + geometry + "</geometry></visual>");
  const std::string path = directory.File("bad_geometry.urdf");
  std::ofstream(path, std::ios::binary) << text;
  const std::string message = ImportError(path, DefaultOptions());
  std::printf("%s\n", message.c_str());
  EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
  return message.substr(std::min(message.size(), path.size() + 2));
}

TEST(UrdfImportTest, NegativeOrNanGeometryIsAnInputErrorNotADroppedGeom) {
  // urdfdom drops a visual whose length is NaN (with a console message) and keeps the model.
  EXPECT_EQ(ErrorWithVisual("<cylinder radius=\"-0.05\" length=\"nan\"/>"),
            "xml: urdfdom: length [nan] is not a valid float; Could not parse visual element for "
            "Link [wrist_1_link]");
  // urdfdom accepts a negative radius: the importer refuses it.
  EXPECT_EQ(ErrorWithVisual("<cylinder radius=\"-0.05\" length=\"0.1\"/>"),
            "link wrist_1_link: cylinder radius and length must be finite and > 0, got radius "
            "-0.05, length 0.1");
  EXPECT_EQ(ErrorWithVisual("<box size=\"0.1 -1 0.1\"/>"),
            "link wrist_1_link: box size must be finite and > 0");
  EXPECT_EQ(ErrorWithVisual("<mesh filename=\"x.stl\" scale=\"1 -1 1\"/>"),
            "link wrist_1_link: mesh x.stl: scale must be finite and > 0");
}

TEST(UrdfImportCliTest, PrintsTheIgnoredTagsAndWritesMeshesBesideTheMjcf) {
  const std::string pvsim = PvsimBinary();
  if (pvsim.empty()) GTEST_SKIP() << "pvsim is not built";
  TemporaryDirectory directory;
  const std::string out = directory.File("ur5e.xml");
  const int status =
      std::system((pvsim + " import-urdf " + VendorUrdf("dae") + " --tool tool0 --out " + out +
                   " >" + directory.File("out.txt") + " 2>&1")
                      .c_str());
  EXPECT_EQ(WEXITSTATUS(status), 0) << ReadText(directory.File("out.txt"));
  const std::string printed = ReadText(directory.File("out.txt"));
  EXPECT_NE(printed.find("ignored 2 <gazebo>, 1 <ros2_control>, 6 <transmission>"),
            std::string::npos)
      << printed;
  EXPECT_NE(printed.find("14 meshes in ur5e_meshes/"), std::string::npos) << printed;
  // The folder moves as a whole: the MJCF names its meshes relative to itself.
  TemporaryDirectory elsewhere;
  fs::copy(directory.File(""), elsewhere.File("moved"), fs::copy_options::recursive);
  fs::remove_all(directory.File("ur5e_meshes"));
  EXPECT_NE(LoadMjcf(elsewhere.File("moved/ur5e.xml")), nullptr);
}


// ---- Arms as vendors ship them: joints off the chain, multi-object OBJ, overlapping collision
// meshes of adjacent links, zero-size visuals, a package folder named unlike its package.xml

constexpr char kShippedArm[] = "tests/data/urdf/shipped_description/urdf/shipped_arm.urdf";

/// Writes the arm as directory/arm.xml with its meshes and loads it with MuJoCo.
std::unique_ptr<mjModel, ModelDeleter> WriteAndLoad(const ImportedArm& arm,
                                                    const TemporaryDirectory& directory) {
  WriteImportedArm(arm, directory.File("arm.xml"));
  return LoadMjcf(directory.File("arm.xml"));
}

bool HasNote(const ImportedArm& arm, const std::string& text) {
  for (const std::string& note : arm.notes) {
    if (note.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string Notes(const ImportedArm& arm) {
  std::string all;
  for (const std::string& note : arm.notes) all += note + "\n";
  return all;
}

/// Body pairs (by name, sorted within the pair) in penetrating contact with every geom pair
/// enabled, arm against arm, at joint angles q.
std::set<std::pair<std::string, std::string>> TouchingBodies(mjModel* m,
                                                             const std::vector<double>& q) {
  for (int g = 0; g < m->ngeom; ++g) m->geom_conaffinity[g] |= m->geom_contype[g];
  std::unique_ptr<mjData, DataDeleter> d(mj_makeData(m));
  for (int j = 0; j < m->njnt; ++j) d->qpos[m->jnt_qposadr[j]] = q[j];
  mj_fwdPosition(m, d.get());
  std::set<std::pair<std::string, std::string>> pairs;
  for (int c = 0; c < d->ncon; ++c) {
    if (d->contact[c].dist >= 0.0) continue;
    std::string a = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[d->contact[c].geom1]);
    std::string b = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[d->contact[c].geom2]);
    if (b < a) std::swap(a, b);
    pairs.emplace(a, b);
  }
  return pairs;
}

TEST(UrdfImportTest, LocksFingersAndASideBranchHeadPanOffTheChain) {
  const std::string urdf = SourcePath(kShippedArm);
  const ImportedArm arm = ImportUrdf(urdf, DefaultOptions());
  ASSERT_EQ(arm.joints.size(), 6u);
  EXPECT_TRUE(HasNote(arm, urdf + ": locked 3 joints off the chain from world to tool0 (--lock "
                                  "NAME=VALUE sets one): head_pan = 0, finger_left_joint = 0, "
                                  "finger_right_joint = 0"))
      << Notes(arm);
  TemporaryDirectory directory;
  const auto model = WriteAndLoad(arm, directory);
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->njnt, 6);
  EXPECT_EQ(model->nu, 6);
  for (const char* locked : {"finger_left", "finger_right", "head"}) {
    const int body = mj_name2id(model.get(), mjOBJ_BODY, locked);
    ASSERT_GE(body, 0) << locked;
    EXPECT_EQ(model->body_jntnum[body], 0) << locked;
  }
}

TEST(UrdfImportTest, LockPutsAJointOffTheChainWhereTheUserSaysWithinItsLimits) {
  const std::string urdf = SourcePath(kShippedArm);
  UrdfImportOptions options = DefaultOptions();
  options.locked_joints = {{"finger_left_joint", 0.02}, {"finger_right_joint", 1.0}};
  const ImportedArm arm = ImportUrdf(urdf, options);
  EXPECT_TRUE(HasNote(arm, "head_pan = 0, finger_left_joint = 0.02, finger_right_joint = 0.04"))
      << Notes(arm);
  TemporaryDirectory directory;
  const auto model = WriteAndLoad(arm, directory);
  ASSERT_NE(model, nullptr);
  // Origins y = ±0.01, axes ±y: the left finger at 0.01 + 0.02, the right at its 0.04 limit.
  EXPECT_NEAR(model->body_pos[3 * mj_name2id(model.get(), mjOBJ_BODY, "finger_left") + 1], 0.03,
              1e-15);
  EXPECT_NEAR(model->body_pos[3 * mj_name2id(model.get(), mjOBJ_BODY, "finger_right") + 1], -0.05,
              1e-15);
  options.locked_joints = {{"elbow_joint", 0.1}};
  EXPECT_EQ(ImportError(urdf, options),
            "command line: --lock: no joint elbow_joint off the chain from world to tool0 (only "
            "those are locked)");
}

TEST(UrdfImportTest, AMultiObjectObjReachesMujocoWhole) {
  const std::string urdf = SourcePath(kShippedArm);
  const std::string obj = SourcePath("tests/data/urdf/shipped_description/meshes/two_objects.obj");
  int faces = 0;
  int objects = 0;
  std::istringstream lines(ReadText(obj));
  for (std::string line; std::getline(lines, line);) {
    faces += line.rfind("f ", 0) == 0;
    objects += line.rfind("o ", 0) == 0;
  }
  ASSERT_EQ(objects, 2);
  const ImportedArm arm = ImportUrdf(urdf, DefaultOptions());
  TemporaryDirectory directory;
  const auto model = WriteAndLoad(arm, directory);
  ASSERT_NE(model, nullptr);
  const int geom = mj_name2id(model.get(), mjOBJ_GEOM, "shoulder_link_visual_0");
  ASSERT_GE(geom, 0);
  EXPECT_EQ(model->mesh_facenum[model->geom_dataid[geom]], faces);
  // The file as it is would reach MuJoCo cut short: only the first object's faces.
  fs::copy_file(obj, directory.File("as_is.obj"));
  std::ofstream(directory.File("as_is.xml"))
      << "<mujoco><asset><mesh name=\"m\" file=\"as_is.obj\"/></asset><worldbody><geom "
         "type=\"mesh\" mesh=\"m\"/></worldbody></mujoco>";
  const auto as_is = LoadMjcf(directory.File("as_is.xml"));
  ASSERT_NE(as_is, nullptr);
  EXPECT_EQ(as_is->mesh_facenum[0], faces / 2);
}

TEST(UrdfImportTest, AdjacentLinksAndLinksTouchingAtRestAreExcludedFromCollisionChecks) {
  const std::string urdf = SourcePath(kShippedArm);
  const ImportedArm arm = ImportUrdf(urdf, DefaultOptions());
  EXPECT_TRUE(HasNote(arm, "excluded from collision checks 1 pairs of links whose collision geoms "
                           "touch with the joints at 0 (MoveIt's convention): base_link / "
                           "upper_arm_link"))
      << Notes(arm);
  TemporaryDirectory directory;
  WriteImportedArm(arm, directory.File("arm.xml"));
  auto model = LoadMjcf(directory.File("arm.xml"));
  ASSERT_NE(model, nullptr);
  const std::vector<double> zero(6, 0.0);
  EXPECT_TRUE(TouchingBodies(model.get(), zero).empty());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<double> q(6);
    for (double& x : q) x = angle(rng);
    for (const auto& [a, b] : TouchingBodies(model.get(), q)) {
      EXPECT_FALSE(a == "base_link" && b == "shoulder_link");
      EXPECT_FALSE(a == "base_link" && b == "upper_arm_link");
    }
  }
  // Without the exclusions the world-welded base touches the shoulder and the upper arm at rest.
  std::string text = ReadText(directory.File("arm.xml"));
  const size_t begin = text.find("  <contact>");
  const size_t end = text.find("</contact>\n");
  ASSERT_NE(begin, std::string::npos);
  ASSERT_NE(end, std::string::npos);
  text.erase(begin, end + 11 - begin);
  std::ofstream(directory.File("no_exclusions.xml")) << text;
  auto unexcluded = LoadMjcf(directory.File("no_exclusions.xml"));
  ASSERT_NE(unexcluded, nullptr);
  const auto touching = TouchingBodies(unexcluded.get(), zero);
  EXPECT_EQ(touching.count({"base_link", "shoulder_link"}), 1u);
  EXPECT_EQ(touching.count({"base_link", "upper_arm_link"}), 1u);
}

TEST(UrdfImportTest, SkipsAZeroSizeBoxAndFindsAPackageByItsFolderName) {
  const std::string urdf = SourcePath(kShippedArm);
  // The URDF names package://shipped_description/; its package.xml says shipped_robot.
  ASSERT_NE(ReadText(SourcePath("tests/data/urdf/shipped_description/package.xml"))
                .find("<name>shipped_robot</name>"),
            std::string::npos);
  const ImportedArm arm = ImportUrdf(urdf, DefaultOptions());
  EXPECT_TRUE(HasNote(arm, urdf + ": skipped 1 zero-size boxes, spheres or cylinders (nothing to "
                                  "draw or collide) of links head"))
      << Notes(arm);
  TemporaryDirectory directory;
  const auto model = WriteAndLoad(arm, directory);
  ASSERT_NE(model, nullptr);
  const int head = mj_name2id(model.get(), mjOBJ_BODY, "head");
  EXPECT_EQ(model->body_geomnum[head], 1);  // the sphere
  EXPECT_EQ(mj_name2id(model.get(), mjOBJ_GEOM, "head_visual_0"), -1);
  EXPECT_EQ(model->geom_type[mj_name2id(model.get(), mjOBJ_GEOM, "head_visual_1")],
            mjGEOM_SPHERE);
}

TEST(UrdfImportTest, ASideBranchRevoluteJointIsLocked) {
  const ImportedArm arm = ImportUrdf(SourcePath("tests/data/urdf/branch.urdf"), DefaultOptions());
  EXPECT_EQ(arm.joints.size(), 6u);
  EXPECT_TRUE(HasNote(arm, "locked 1 joints off the chain from base_link to tool0")) << Notes(arm);
}

}  // namespace
}  // namespace pvsim::import
