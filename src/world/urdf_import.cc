// URDF → MJCF importer: urdfdom parsing with captured diagnostics, chain validation and the MJCF
// writer.
#include "world/urdf_import.h"

#include <console_bridge/console.h>
#include <mujoco/mujoco.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/errors.h"
#include "world/world.h"

namespace pvsim::world {
namespace {

constexpr char kCommandLine[] = "command line";
constexpr char kCameraName[] = "wrist_camera";
constexpr char kSiteName[] = "wrist_camera_optical_centre";
constexpr double kCameraHousingMass = 0.1;   // kg, a small industrial camera with its lens
constexpr double kNegligibleMass = 1e-6;     // kg, stands for "massless" where MuJoCo needs a mass
constexpr double kNegligibleInertia = 1e-9;  // kg·m²

/// Collects urdfdom's console_bridge errors while alive, so that a failed parse can say why in one
/// line. console_bridge keeps one global handler: imports must not run concurrently.
class ConsoleCapture : public console_bridge::OutputHandler {
 public:
  ConsoleCapture() { console_bridge::useOutputHandler(this); }
  ~ConsoleCapture() override { console_bridge::restorePreviousOutputHandler(); }
  ConsoleCapture(const ConsoleCapture&) = delete;
  ConsoleCapture& operator=(const ConsoleCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) messages_.push_back(text);
  }

  /// The errors seen, joined with "; " on one line.
  std::string Joined() const {
    std::string joined;
    for (const std::string& message : messages_) {
      std::string line = message;
      for (char& c : line) {
        if (c == '\n' || c == '\r' || c == '\t') c = ' ';
      }
      while (!line.empty() && line.back() == ' ') line.pop_back();
      if (line.empty()) continue;
      if (!joined.empty()) joined += "; ";
      joined += line;
    }
    return joined;
  }

 private:
  std::vector<std::string> messages_;
};

Eigen::Isometry3d FromPose(const urdf::Pose& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  T.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return T;
}

bool IsMovable(const urdf::Joint& joint) {
  return joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::CONTINUOUS;
}

std::string JointTypeName(const urdf::Joint& joint) {
  switch (joint.type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

double RoundSignificant(double x, int digits) {
  if (x == 0.0 || !std::isfinite(x)) return x;
  char text[64];
  std::snprintf(text, sizeof(text), "%.*e", digits - 1, x);
  return std::strtod(text, nullptr);
}

/// urdfdom keeps colours as float: the shortest text of that float.
std::string FormatFloat(float x) {
  char text[32];
  const std::to_chars_result result = std::to_chars(text, text + sizeof(text), x);
  PVSIM_THROW_UNLESS(result.ec == std::errc(), x);
  return std::string(text, result.ptr);
}

/// A rotated inertia tensor without rotation round-off: 10 significant digits, and zero for entries
/// below 1e-12 of the largest one (the tensor's value matters far less than the kinematics).
Eigen::Matrix3d CleanTensor(const Eigen::Matrix3d& I) {
  const double scale = I.cwiseAbs().maxCoeff();
  Eigen::Matrix3d clean = I.unaryExpr(
      [scale](double x) { return std::abs(x) < 1e-12 * scale ? 0.0 : RoundSignificant(x, 10); });
  return 0.5 * (clean + clean.transpose());
}

std::string Join(const std::vector<std::string>& items) {
  std::string joined;
  for (const std::string& item : items) joined += (joined.empty() ? "" : ", ") + item;
  return joined;
}

/// Attribute text of three numbers.
std::string Vec3(const Eigen::Vector3d& v) {
  return FormatExactNumber(v.x()) + " " + FormatExactNumber(v.y()) + " " + FormatExactNumber(v.z());
}

/// MuJoCo quaternion text (w x y z) with w ≥ 0, so that equal rotations print the same.
std::string Quat(Eigen::Quaterniond q) {
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return FormatExactNumber(q.w()) + " " + FormatExactNumber(q.x()) + " " +
         FormatExactNumber(q.y()) + " " + FormatExactNumber(q.z());
}

/// pos="..." quat="..." attributes of a pose, omitting the identity parts.
std::string PoseAttributes(const Eigen::Vector3d& position, const Eigen::Quaterniond& rotation) {
  std::string attributes;
  if (position != Eigen::Vector3d::Zero()) attributes += " pos=\"" + Vec3(position) + "\"";
  const Eigen::Quaterniond identity = Eigen::Quaterniond::Identity();
  if (!(rotation.coeffs() == identity.coeffs())) attributes += " quat=\"" + Quat(rotation) + "\"";
  return attributes;
}

std::string UrdfPoseAttributes(const urdf::Pose& pose) {
  return PoseAttributes(
      Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z),
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z));
}

/// The chain as validated: every link from the root to the end (tool link and fixed descendants).
struct Chain {
  std::vector<urdf::LinkConstSharedPtr> links;  // root first; links[i>0] has a parent joint
  std::vector<urdf::JointConstSharedPtr> movable_joints;  // root to tool
  size_t tool_index = 0;                                  // index of the tool link in links
};

class Importer {
 public:
  Importer(const std::string& path, const UrdfImportOptions& options)
      : path_(path), options_(options) {}

  ImportedArm Run() {
    CheckOptions();
    ReadModel();
    BuildChain();
    CheckJoints();
    CheckLinks();
    ComputeServos();
    arm_.mjcf = WriteMjcf();
    CheckWithMujoco(arm_.mjcf);
    return arm_;
  }

 private:
  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw InputError(path_, field, problem);
  }

  void CheckOptions() const {
    if (options_.tool_link.empty()) {
      throw InputError(kCommandLine, "--tool",
                       "the tool link is required (the link that carries the camera)");
    }
    if (!options_.camera_position.allFinite() || !options_.camera_rpy.allFinite()) {
      throw InputError(kCommandLine, "--camera-mount", "values must be finite");
    }
    if (!(options_.camera_fovy_deg > 0.0 && options_.camera_fovy_deg < 170.0)) {
      throw InputError(kCommandLine, "--camera-fovy-deg", "must be in (0, 170) degrees");
    }
    if (!(options_.servo_bandwidth_hz > 0.0 && std::isfinite(options_.servo_bandwidth_hz))) {
      throw InputError(kCommandLine, "--servo-hz", "must be a finite frequency > 0");
    }
    if (!(options_.servo_damping_ratio > 0.0 && std::isfinite(options_.servo_damping_ratio))) {
      throw InputError(kCommandLine, "--damping-ratio", "must be finite and > 0");
    }
    CheckPerJoint(options_.armature, "--armature");
    CheckPerJoint(options_.damping, "--damping");
  }

  static void CheckPerJoint(const std::vector<double>& values, const std::string& field) {
    if (values.empty()) return;
    if (values.size() != static_cast<size_t>(kImportedArmJoints)) {
      throw InputError(kCommandLine, field,
                       "expected " + std::to_string(kImportedArmJoints) + " values, got " +
                           std::to_string(values.size()));
    }
    for (double v : values) {
      if (!(v >= 0.0 && std::isfinite(v))) {
        throw InputError(kCommandLine, field,
                         "values must be finite and ≥ 0, got " + FormatExactNumber(v));
      }
    }
  }

  void ReadModel() {
    namespace fs = std::filesystem;
    std::error_code error;
    if (!fs::exists(path_, error)) Fail("", "no such file");
    if (!fs::is_regular_file(path_, error)) Fail("", "not a regular file");
    std::ifstream in(path_, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in.good() && !in.eof()) Fail("", "cannot read the file");
    if (text.str().empty()) Fail("xml", "the file is empty");

    ConsoleCapture capture;
    try {
      model_ = urdf::parseURDF(text.str());
    } catch (const std::exception& e) {
      Fail("xml", std::string("urdfdom could not parse it: ") + e.what());
    }
    if (!model_) {
      const std::string why = capture.Joined();
      Fail("xml",
           "urdfdom could not parse it (returned no model)" + (why.empty() ? "" : ": " + why));
    }
    arm_.robot_name = model_->getName();
  }

  void BuildChain() {
    const urdf::LinkConstSharedPtr root = model_->getRoot();
    if (!root) Fail("xml", "urdfdom found no root link");
    arm_.root_link = root->name;
    const urdf::LinkConstSharedPtr tool = model_->getLink(options_.tool_link);
    if (!tool) {
      std::vector<urdf::LinkSharedPtr> all;
      model_->getLinks(all);
      std::vector<std::string> names;
      for (const auto& link : all) names.push_back(link->name);
      std::sort(names.begin(), names.end());
      Fail("tool link " + options_.tool_link, "no such link (links: " + Join(names) + ")");
    }
    arm_.tool_link = tool->name;

    // Root to tool, then the tool's descendants: every link must have at most one child joint.
    std::vector<urdf::LinkConstSharedPtr> path;
    for (urdf::LinkConstSharedPtr link = tool; link; link = link->getParent()) path.push_back(link);
    std::reverse(path.begin(), path.end());
    for (size_t i = 0; i + 1 < path.size(); ++i) CheckSerial(*path[i]);
    chain_.links = path;
    chain_.tool_index = path.size() - 1;
    for (urdf::LinkConstSharedPtr link = tool; !link->child_links.empty();) {
      CheckSerial(*link);
      const urdf::JointConstSharedPtr joint = link->child_joints.front();
      if (joint->type != urdf::Joint::FIXED) {
        Fail("joint " + joint->name, JointTypeName(*joint) + " joint beyond the tool link " +
                                         tool->name + ", expected only fixed joints there");
      }
      link = link->child_links.front();
      chain_.links.push_back(link);
    }
  }

  void CheckSerial(const urdf::Link& link) const {
    if (link.child_joints.size() > 1) {
      std::vector<std::string> names;
      for (const auto& joint : link.child_joints) names.push_back(joint->name);
      Fail("link " + link.name, "branch (" + std::to_string(link.child_joints.size()) +
                                    " child joints: " + Join(names) +
                                    "), expected one serial chain");
    }
  }

  void CheckJoints() {
    for (size_t i = 1; i <= chain_.tool_index; ++i) {
      const urdf::JointConstSharedPtr joint = chain_.links[i]->parent_joint;
      if (joint->type == urdf::Joint::FIXED) continue;
      if (!IsMovable(*joint)) {
        Fail("joint " + joint->name,
             JointTypeName(*joint) + " joint, expected revolute or continuous");
      }
      chain_.movable_joints.push_back(joint);
    }
    const size_t count = chain_.movable_joints.size();
    if (count != static_cast<size_t>(kImportedArmJoints)) {
      Fail("chain", std::to_string(count) + " revolute or continuous joints from " +
                        arm_.root_link + " to " + arm_.tool_link + ", expected " +
                        std::to_string(kImportedArmJoints));
    }
    for (int i = 0; i < kImportedArmJoints; ++i) {
      const urdf::Joint& joint = *chain_.movable_joints[i];
      const std::string field = "joint " + joint.name;
      ImportedJoint& out = arm_.joints[i];
      out.name = joint.name;
      out.continuous = joint.type == urdf::Joint::CONTINUOUS;
      const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
      if (!axis.allFinite() || axis.norm() < 1e-12)
        Fail(field, "axis must be a finite non-zero vector");
      if (!joint.limits)
        Fail(field, "no <limit> element (effort and velocity limits are required)");
      const urdf::JointLimits& limits = *joint.limits;
      if (!out.continuous) {
        if (!std::isfinite(limits.lower) || !std::isfinite(limits.upper)) {
          Fail(field, "limit lower and upper must be finite");
        }
        if (!(limits.lower < limits.upper)) {
          Fail(field, "limit lower " + FormatExactNumber(limits.lower) + " must be below upper " +
                          FormatExactNumber(limits.upper) + " (missing lower/upper limits?)");
        }
        out.lower = limits.lower;
        out.upper = limits.upper;
      }
      if (!(limits.effort > 0.0 && std::isfinite(limits.effort))) {
        Fail(field, "limit effort must be finite and > 0, got " + FormatExactNumber(limits.effort));
      }
      if (!(limits.velocity > 0.0 && std::isfinite(limits.velocity))) {
        Fail(field,
             "limit velocity must be finite and > 0, got " + FormatExactNumber(limits.velocity));
      }
      out.effort = limits.effort;
      out.velocity = limits.velocity;
      out.armature = options_.armature.empty()
                         ? RoundSignificant(kArmaturePerEffort * out.effort, 4)
                         : options_.armature[i];
      if (!options_.damping.empty()) {
        out.damping = options_.damping[i];
      } else if (joint.dynamics && joint.dynamics->damping > 0.0) {
        if (!std::isfinite(joint.dynamics->damping)) Fail(field, "dynamics damping must be finite");
        out.damping = joint.dynamics->damping;
      } else {
        out.damping = RoundSignificant(kDampingPerEffort * out.effort, 4);
      }
    }
  }

  void CheckLinks() const {
    for (size_t i = 0; i < chain_.links.size(); ++i) {
      const urdf::Link& link = *chain_.links[i];
      const std::string field = "link " + link.name;
      const bool moves = i > 0 && IsMovable(*link.parent_joint);
      if (link.inertial) {
        const urdf::Inertial& in = *link.inertial;
        const Eigen::Matrix<double, 7, 1> values = (Eigen::Matrix<double, 7, 1>() << in.mass,
                                                    in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz)
                                                       .finished();
        if (!values.allFinite() || in.mass < 0.0)
          Fail(field, "inertial mass and inertia must be finite, mass ≥ 0");
      }
      if (moves && (!link.inertial || !(link.inertial->mass > 0.0))) {
        Fail(field,
             "moved by joint " + link.parent_joint->name + " but has no <inertial> with mass > 0");
      }
      for (const auto& visual : link.visual_array) CheckGeometry(field, visual->geometry);
      for (const auto& collision : link.collision_array) CheckGeometry(field, collision->geometry);
    }
  }

  void CheckGeometry(const std::string& field, const urdf::GeometrySharedPtr& geometry) const {
    if (!geometry) Fail(field, "a visual or collision element has no geometry");
    if (geometry->type == urdf::Geometry::MESH) {
      Fail(field, "mesh geometry is not supported, use box, cylinder or sphere primitives");
    }
  }

  /// Pose of every chain link at q = 0 in the root frame.
  std::vector<Eigen::Isometry3d> ZeroPoses() const {
    std::vector<Eigen::Isometry3d> poses(chain_.links.size(), Eigen::Isometry3d::Identity());
    for (size_t i = 1; i < chain_.links.size(); ++i) {
      poses[i] =
          poses[i - 1] * FromPose(chain_.links[i]->parent_joint->parent_to_joint_origin_transform);
    }
    return poses;
  }

  void ComputeServos() {
    const std::vector<Eigen::Isometry3d> poses = ZeroPoses();
    const double omega = 2.0 * M_PI * options_.servo_bandwidth_hz;
    int joint_index = -1;
    for (size_t i = 1; i < chain_.links.size(); ++i) {
      const urdf::Joint& joint = *chain_.links[i]->parent_joint;
      if (!IsMovable(joint)) continue;
      ++joint_index;
      if (joint_index >= kImportedArmJoints) break;
      const Eigen::Vector3d axis =
          poses[i].linear() *
          Eigen::Vector3d(joint.axis.x, joint.axis.y, joint.axis.z).normalized();
      const Eigen::Vector3d point = poses[i].translation();
      double inertia = 0.0;
      for (size_t k = i; k < chain_.links.size(); ++k) {
        const urdf::InertialSharedPtr& in = chain_.links[k]->inertial;
        if (!in) continue;
        const Eigen::Isometry3d com_pose = poses[k] * FromPose(in->origin);
        Eigen::Matrix3d I_com;
        I_com << in->ixx, in->ixy, in->ixz, in->ixy, in->iyy, in->iyz, in->ixz, in->iyz, in->izz;
        const Eigen::Matrix3d I_root = com_pose.linear() * I_com * com_pose.linear().transpose();
        const Eigen::Vector3d lever = (com_pose.translation() - point).cross(axis);
        inertia += axis.dot(I_root * axis) + in->mass * lever.squaredNorm();
      }
      ImportedJoint& out = arm_.joints[joint_index];
      out.nominal_inertia = inertia + out.armature;
      out.kp = RoundSignificant(out.nominal_inertia * omega * omega, 4);
      out.kv =
          RoundSignificant(2.0 * options_.servo_damping_ratio * out.nominal_inertia * omega, 4);
    }
  }

  std::string GeomAttributes(const urdf::Geometry& geometry) const {
    switch (geometry.type) {
      case urdf::Geometry::SPHERE: {
        const auto& sphere = static_cast<const urdf::Sphere&>(geometry);
        return "type=\"sphere\" size=\"" + FormatExactNumber(sphere.radius) + "\"";
      }
      case urdf::Geometry::BOX: {
        const auto& box = static_cast<const urdf::Box&>(geometry);
        return "type=\"box\" size=\"" +
               Vec3(0.5 * Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z)) + "\"";
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
        return "type=\"cylinder\" size=\"" + FormatExactNumber(cylinder.radius) + " " +
               FormatExactNumber(0.5 * cylinder.length) + "\"";
      }
      default:
        PVSIM_THROW_UNLESS(false, "mesh geometry passed validation");
        return {};
    }
  }

  void WriteLinkContents(std::ostringstream& out, const urdf::Link& link, size_t index,
                         const std::string& indent) const {
    const bool has_geometry = !link.visual_array.empty() || !link.collision_array.empty();
    if (!(link.inertial && link.inertial->mass > 0.0) && has_geometry) {
      // A URDF link without mass is massless; MuJoCo would infer a mass from the (density 0) geoms
      // and reject it, so such a link gets a negligible explicit inertial instead.
      out << indent << "<inertial pos=\"0 0 0\" mass=\"" << FormatExactNumber(kNegligibleMass)
          << "\" diaginertia=\"" << FormatExactNumber(kNegligibleInertia) << " "
          << FormatExactNumber(kNegligibleInertia) << " " << FormatExactNumber(kNegligibleInertia)
          << "\"/>\n";
    }
    if (link.inertial && link.inertial->mass > 0.0) {
      const urdf::Inertial& in = *link.inertial;
      Eigen::Matrix3d I_com;
      I_com << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Eigen::Matrix3d R = FromPose(in.origin).linear();
      const Eigen::Matrix3d I = CleanTensor(R * I_com * R.transpose());
      out << indent << "<inertial pos=\""
          << Vec3(Eigen::Vector3d(in.origin.position.x, in.origin.position.y, in.origin.position.z))
          << "\" mass=\"" << FormatExactNumber(in.mass) << "\" fullinertia=\""
          << FormatExactNumber(I(0, 0)) << " " << FormatExactNumber(I(1, 1)) << " "
          << FormatExactNumber(I(2, 2)) << " " << FormatExactNumber(I(0, 1)) << " "
          << FormatExactNumber(I(0, 2)) << " " << FormatExactNumber(I(1, 2)) << "\"/>\n";
    }
    if (index > 0 && IsMovable(*link.parent_joint)) {
      const urdf::Joint& joint = *link.parent_joint;
      const ImportedJoint& params = FindJoint(joint.name);
      out << indent << "<joint name=\"" << joint.name << "\" type=\"hinge\" axis=\""
          << Vec3(Eigen::Vector3d(joint.axis.x, joint.axis.y, joint.axis.z).normalized()) << "\"";
      if (params.continuous) {
        out << " limited=\"false\"";
      } else {
        out << " limited=\"true\" range=\"" << FormatExactNumber(params.lower) << " "
            << FormatExactNumber(params.upper) << "\"";
      }
      out << " damping=\"" << FormatExactNumber(params.damping) << "\" armature=\""
          << FormatExactNumber(params.armature) << "\"/>\n";
    }
    int k = 0;
    for (const auto& visual : link.visual_array) {
      std::string rgba = "0.7 0.7 0.7 1";
      if (visual->material) {
        const urdf::Color& c = visual->material->color;
        rgba = FormatFloat(c.r) + " " + FormatFloat(c.g) + " " + FormatFloat(c.b) + " " +
               FormatFloat(c.a);
      }
      out << indent << "<geom name=\"" << link.name << "_visual_" << k++ << "\" "
          << GeomAttributes(*visual->geometry) << UrdfPoseAttributes(visual->origin) << " rgba=\""
          << rgba << "\" group=\"2\" contype=\"0\" conaffinity=\"0\" density=\"0\"/>\n";
    }
    k = 0;
    for (const auto& collision : link.collision_array) {
      out << indent << "<geom name=\"" << link.name << "_collision_" << k++ << "\" "
          << GeomAttributes(*collision->geometry) << UrdfPoseAttributes(collision->origin)
          << " group=\"3\" contype=\"2\" conaffinity=\"1\" density=\"0\"/>\n";
    }
    if (index == chain_.tool_index) WriteCamera(out, indent);
  }

  /// The camera, its optical-centre site and a small housing behind the optical centre, in the tool
  /// frame.
  void WriteCamera(std::ostringstream& out, const std::string& indent) const {
    const Eigen::Vector3d& p = options_.camera_position;
    const Eigen::Vector3d& rpy = options_.camera_rpy;
    const Eigen::Matrix3d R_tool_cv = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                                       Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                                       Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                                          .toRotationMatrix();
    const Eigen::Matrix3d R_tool_mjcam = R_tool_cv * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    const Eigen::Quaterniond q_cv(R_tool_cv);
    out << indent << "<camera name=\"" << kCameraName << "\" pos=\"" << Vec3(p) << "\" quat=\""
        << Quat(Eigen::Quaterniond(R_tool_mjcam)) << "\" fovy=\""
        << FormatExactNumber(options_.camera_fovy_deg) << "\"/>\n";
    out << indent << "<site name=\"" << kSiteName << "\" pos=\"" << Vec3(p) << "\" quat=\""
        << Quat(q_cv) << "\" size=\"0.004\" group=\"4\" rgba=\"1 0.2 0.2 1\"/>\n";
    // The housing is its own welded body (so that its mass counts whatever the tool link's
    // inertial), in the CV camera frame; housing and lens stay behind the optical centre (z < 0):
    // the camera never sees them.
    out << indent << "<body name=\"" << kCameraName << "_housing\"" << PoseAttributes(p, q_cv)
        << ">\n";
    out << indent << "  <geom name=\"" << kCameraName
        << "_housing\" type=\"box\" size=\"0.03 0.022 0.02\" pos=\"0 0 -0.022\" rgba=\"0.12 0.12 "
           "0.13 1\""
        << " group=\"2\" contype=\"2\" conaffinity=\"1\" mass=\""
        << FormatExactNumber(kCameraHousingMass) << "\"/>\n";
    out << indent << "  <geom name=\"" << kCameraName
        << "_lens\" type=\"cylinder\" size=\"0.012 0.005\" pos=\"0 0 -0.007\" rgba=\"0.02 0.02 "
           "0.02 1\""
        << " group=\"2\" contype=\"0\" conaffinity=\"0\" density=\"0\"/>\n";
    out << indent << "</body>\n";
  }

  const ImportedJoint& FindJoint(const std::string& name) const {
    for (const ImportedJoint& joint : arm_.joints) {
      if (joint.name == name) return joint;
    }
    PVSIM_THROW_UNLESS(false, "joint not in the chain", name);
    return arm_.joints.front();
  }

  std::string WriteMjcf() const {
    const std::string source = std::filesystem::path(path_).filename().string();
    const Eigen::Vector3d& p = options_.camera_position;
    const Eigen::Vector3d& rpy = options_.camera_rpy;
    std::ostringstream out;
    out << "<!-- Generated by pvsim import-urdf from " << source << " (tool link " << arm_.tool_link
        << "); do not edit: change the URDF or the options\n"
        << "     and regenerate (models/README.md). Camera mount x y z roll pitch yaw: " << Vec3(p)
        << " " << Vec3(rpy) << ";\n"
        << "     servos " << FormatExactNumber(options_.servo_bandwidth_hz) << " Hz, damping ratio "
        << FormatExactNumber(options_.servo_damping_ratio)
        << " at each joint's inertia at q = 0; ctrl = reference angle (rad). -->\n";
    out << "<mujoco model=\"" << arm_.robot_name << "\">\n";
    out << "  <compiler angle=\"radian\"/>\n";
    out << "  <custom>\n";
    for (const ImportedJoint& joint : arm_.joints) {
      out << "    <numeric name=\"" << joint.name << "_velocity_limit\" data=\""
          << FormatExactNumber(joint.velocity) << "\"/>\n";
    }
    out << "  </custom>\n";
    out << "  <worldbody>\n";
    std::string indent = "    ";
    for (size_t i = 0; i < chain_.links.size(); ++i) {
      const urdf::Link& link = *chain_.links[i];
      out << indent << "<body name=\"" << link.name << "\"";
      if (i > 0) out << UrdfPoseAttributes(link.parent_joint->parent_to_joint_origin_transform);
      out << ">\n";
      indent += "  ";
      WriteLinkContents(out, link, i, indent);
    }
    for (size_t i = 0; i < chain_.links.size(); ++i) {
      indent.resize(indent.size() - 2);
      out << indent << "</body>\n";
    }
    out << "  </worldbody>\n";
    out << "  <actuator>\n";
    for (const ImportedJoint& joint : arm_.joints) {
      out << "    <general name=\"" << joint.name << "_servo\" joint=\"" << joint.name
          << "\" gaintype=\"fixed\" biastype=\"affine\" gainprm=\"" << FormatExactNumber(joint.kp)
          << "\" biasprm=\"0 " << FormatExactNumber(-joint.kp) << " "
          << FormatExactNumber(-joint.kv) << "\" forcelimited=\"true\" forcerange=\""
          << FormatExactNumber(-joint.effort) << " " << FormatExactNumber(joint.effort) << "\"";
      if (joint.continuous) {
        out << " ctrllimited=\"false\"";
      } else {
        out << " ctrllimited=\"true\" ctrlrange=\"" << FormatExactNumber(joint.lower) << " "
            << FormatExactNumber(joint.upper) << "\"";
      }
      out << "/>\n";
    }
    out << "  </actuator>\n";
    out << "</mujoco>\n";
    return out.str();
  }

  /// Compiles the generated text with MuJoCo through a virtual file, so that a model MuJoCo would
  /// reject (for example a non-physical inertia) fails here, naming MuJoCo's reason.
  void CheckWithMujoco(const std::string& mjcf) const {
    mjVFS vfs;
    mj_defaultVFS(&vfs);
    const char* name = "imported_arm.xml";
    if (mj_makeEmptyFileVFS(&vfs, name, static_cast<int>(mjcf.size())) != 0) {
      mj_deleteVFS(&vfs);
      throw InternalError("MuJoCo's virtual file system refused the generated MJCF");
    }
    const int index = mj_findFileVFS(&vfs, name);
    std::copy(mjcf.begin(), mjcf.end(), static_cast<char*>(vfs.filedata[index]));
    char error[1024] = "";
    InstallMujocoMessageHandlers();
    mjModel* model = mj_loadXML(name, &vfs, error, sizeof(error));
    mj_deleteVFS(&vfs);
    if (!model) {
      std::string why = error;
      for (char& c : why) {
        if (c == '\n') c = ' ';
      }
      Fail("mjcf", "MuJoCo rejects the generated model: " + why);
    }
    mj_deleteModel(model);
  }

  const std::string path_;
  const UrdfImportOptions& options_;
  urdf::ModelInterfaceSharedPtr model_;
  Chain chain_;
  ImportedArm arm_;
};

}  // namespace

std::string FormatExactNumber(double x) {
  if (x == 0.0) return "0";
  char text[64];
  const std::to_chars_result result = std::to_chars(text, text + sizeof(text), x);
  PVSIM_THROW_UNLESS(result.ec == std::errc(), x);
  return std::string(text, result.ptr);
}

ImportedArm ImportUrdf(const std::string& urdf_path, const UrdfImportOptions& options) {
  return Importer(urdf_path, options).Run();
}

void WriteImportedArm(const ImportedArm& arm, const std::string& out_path) {
  const std::string temporary = out_path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << arm.mjcf;
    out.flush();
    if (!out) {
      std::remove(temporary.c_str());
      throw InputError(out_path, "", "cannot write the file");
    }
  }
  std::error_code error;
  std::filesystem::rename(temporary, out_path, error);
  if (error) {
    std::remove(temporary.c_str());
    throw InputError(out_path, "", "cannot write the file: " + error.message());
  }
}

}  // namespace pvsim::world
