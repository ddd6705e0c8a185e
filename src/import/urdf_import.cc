// URDF → MJCF importer: urdfdom parsing with captured diagnostics, chain validation and the MJCF
// writer.
#include "import/urdf_import.h"

#include <console_bridge/console.h>
#include <mujoco/mujoco.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <utility>

#include "core/atomic_file.h"
#include "core/errors.h"
#include "world/world.h"

namespace pvsim::import {
namespace {

constexpr char kCommandLine[] = "command line";
constexpr char kCameraName[] = "wrist_camera";
constexpr char kSiteName[] = "wrist_camera_optical_centre";
constexpr double kCameraHousingMass = 0.1;   // kg, a small industrial camera with its lens
constexpr double kNegligibleMass = 1e-6;     // kg, stands for "massless" where MuJoCo needs a mass
constexpr double kNegligibleInertia = 1e-9;  // kg·m²
/// Postures sampled for the servos' largest inertia, and the ratio of that to the nominal one
/// (at q = 0 or mid-range) above which a servo is tuned at the largest.
constexpr int kWorkspaceSamples = 512;
constexpr double kWorkspaceInertiaRatio = 2.0;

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
/// The inertial of a link, or of a link and the links merged into it: mass, centre of mass and
/// tensor about it, both in the link's body frame.
struct BodyInertial {
  double mass = 0.0;                                  // kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // m, body frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // kg·m², about com, body axes
  bool from_urdf_only = true;  // true: exactly the URDF's own inertial (written as before merges)
};

/// One link of the tree, in depth-first pre-order (a subtree is a contiguous range).
struct TreeNode {
  urdf::LinkConstSharedPtr link;
  int parent = -1;                                              // index in nodes, -1 for the root
  int subtree_end = 0;                                          // one past the last descendant
  Eigen::Isometry3d zero_pose = Eigen::Isometry3d::Identity();  // in the root frame at q = 0
  /// Its parent joint's origin, times the motion of a locked joint off the chain (identity for the
  /// root).
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  BodyInertial inertial;         // after merges
  bool on_chain = false;         // on the path from the root to the tool link
  bool moves = false;            // its parent joint is a chain joint: written as a hinge
  bool locked_off_zero = false;  // a joint off the chain locked at a value other than 0
};

constexpr int kMaxXmlDepth = 200;   // a URDF nests about 6 deep; TinyXML recurses per level
constexpr size_t kMaxLinks = 1000;  // bounds the recursion of the MJCF writer
constexpr char kWorldLink[] = "world";

/// Counts the elements directly inside the document's root element (by name) and refuses a nesting
/// deeper than kMaxXmlDepth before urdfdom's TinyXML, which recurses per level, can overflow the
/// stack. Comments, CDATA, processing instructions and quoted attribute values are skipped.
std::map<std::string, int> TopLevelElements(const std::string& text, const std::string& path) {
  std::map<std::string, int> counts;
  int depth = 0;
  size_t i = 0;
  const auto skip_past = [&text](size_t from, const char* end) {
    const size_t found = text.find(end, from);
    return found == std::string::npos ? text.size() : found + std::strlen(end);
  };
  while ((i = text.find('<', i)) != std::string::npos) {
    if (text.compare(i, 4, "<!--") == 0) {
      i = skip_past(i + 4, "-->");
    } else if (text.compare(i, 9, "<![CDATA[") == 0) {
      i = skip_past(i + 9, "]]>");
    } else if (text.compare(i, 2, "<?") == 0) {
      i = skip_past(i + 2, "?>");
    } else if (text.compare(i, 2, "<!") == 0) {
      i = skip_past(i + 2, ">");
    } else if (text.compare(i, 2, "</") == 0) {
      depth = std::max(0, depth - 1);
      i = skip_past(i + 2, ">");
    } else {
      size_t end = i + 1;
      while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end])) &&
             text[end] != '/' && text[end] != '>') {
        ++end;
      }
      const std::string name = text.substr(i + 1, end - i - 1);
      char quote = 0;
      for (; end < text.size(); ++end) {
        const char c = text[end];
        if (quote != 0) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      const bool self_closing = end < text.size() && text[end - 1] == '/';
      if (depth == 1) ++counts[name];
      if (!self_closing && ++depth > kMaxXmlDepth) {
        throw InputError(path, "xml",
                         "elements nest deeper than " + std::to_string(kMaxXmlDepth) + " levels");
      }
      i = end + 1;
    }
  }
  return counts;
}

bool IsPositiveDefinite(const Eigen::Matrix3d& I, double threshold) {
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I, Eigen::EigenvaluesOnly)
             .eigenvalues()
             .minCoeff() > threshold;
}

/// Moves `child` (given in its own body frame) into the frame of its parent through
/// parent_T_child and adds it to `parent` (parallel-axis theorem).
void MergeInto(BodyInertial& parent, const BodyInertial& child,
               const Eigen::Isometry3d& parent_T_child) {
  if (!(child.mass > 0.0)) return;
  const Eigen::Vector3d child_com = parent_T_child * child.com;
  const Eigen::Matrix3d child_inertia =
      parent_T_child.linear() * child.inertia * parent_T_child.linear().transpose();
  const double mass = parent.mass + child.mass;
  const Eigen::Vector3d com = (parent.mass * parent.com + child.mass * child_com) / mass;
  const auto shifted = [&com](double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& I) {
    const Eigen::Vector3d d = c - com;
    return Eigen::Matrix3d(I +
                           m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  parent.inertia = shifted(parent.mass, parent.com, parent.inertia) +
                   shifted(child.mass, child_com, child_inertia);
  parent.mass = mass;
  parent.com = com;
  parent.from_urdf_only = false;
}

/// A file name made of letters, digits, '_', '-' and '.' only.
std::string SafeFileName(const std::string& name) {
  std::string safe = name;
  for (char& c : safe) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') c = '_';
  }
  return safe;
}

class Importer {
 public:
  Importer(const std::string& path, const UrdfImportOptions& options)
      : path_(path), options_(options) {}

  ImportedArm Run() {
    CheckOptions();
    ReadModel();
    BuildTree();
    BuildChain();
    CheckJoints();
    CheckLinks();
    ReadMeshes();
    MergeInertials();
    ComputeServos();
    ExcludeAdjacentContacts();
    arm_.mjcf = WriteMjcf();
    if (ExcludeContactsAtRest(arm_.mjcf)) arm_.mjcf = WriteMjcf();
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
    if (!(options_.continuous_range > 0.0 && std::isfinite(options_.continuous_range))) {
      throw InputError(kCommandLine, "--continuous-range", "must be finite and > 0 rad");
    }
    const std::string& directory = options_.mesh_directory;
    if (directory.empty() || std::filesystem::path(directory).is_absolute() ||
        directory.find("..") != std::string::npos) {
      throw InputError(kCommandLine, "mesh directory",
                       "must be a relative folder name without '..', got '" + directory + "'");
    }
    CheckPerJoint(options_.armature, "--armature", -1);
    CheckPerJoint(options_.damping, "--damping", -1);
  }

  /// Checks per-joint option values; `joints` < 0 checks the values alone (the chain is not known
  /// yet).
  static void CheckPerJoint(const std::vector<double>& values, const std::string& field,
                            int joints) {
    if (values.empty()) return;
    if (joints >= 0 && values.size() != static_cast<size_t>(joints)) {
      throw InputError(kCommandLine, field,
                       "expected " + std::to_string(joints) + " values (one per joint), got " +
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
    // Read whole and parsed into a DOM: a 512 MiB sparse file took 1.1 GB; vendor URDFs are kB.
    constexpr std::uintmax_t kMaxUrdfBytes = std::uintmax_t{16} << 20;
    if (fs::file_size(path_, error) > kMaxUrdfBytes) {
      Fail("", "is larger than " + std::to_string(kMaxUrdfBytes >> 20) + " MiB");
    }
    std::ifstream in(path_, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in.good() && !in.eof()) Fail("", "cannot read the file");
    if (text.str().empty()) Fail("xml", "the file is empty");

    std::vector<std::string> ignored;
    for (const auto& [name, count] : TopLevelElements(text.str(), path_)) {
      if (name != "link" && name != "joint" && name != "material") {
        ignored.push_back(std::to_string(count) + " <" + name + ">");
      }
    }
    if (!ignored.empty()) {
      arm_.notes.push_back(path_ + ": ignored " + Join(ignored) +
                           ": the simulator uses links, joints and materials only");
    }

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
    // urdfdom drops a visual or collision it cannot parse (a negative radius, a NaN length) with
    // an error message but still returns the model: that is an error of the file, not a smaller
    // arm.
    const std::string dropped = capture.Joined();
    if (!dropped.empty()) Fail("xml", "urdfdom: " + dropped);
    arm_.robot_name = model_->getName();
  }

  /// Every link reachable from the root, depth first, with its pose at q = 0.
  void BuildTree() {
    const urdf::LinkConstSharedPtr root = model_->getRoot();
    if (!root) Fail("xml", "urdfdom found no root link");
    arm_.root_link = root->name;
    std::vector<urdf::LinkSharedPtr> all;
    model_->getLinks(all);
    if (all.size() > kMaxLinks) {
      Fail("xml", std::to_string(all.size()) + " links, at most " + std::to_string(kMaxLinks) +
                      " are supported");
    }
    // Explicit stack: (link, parent index); children pushed in reverse to visit them in order.
    std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack = {{root, -1}};
    while (!stack.empty()) {
      const auto [link, parent] = stack.back();
      stack.pop_back();
      TreeNode node;
      node.link = link;
      node.parent = parent;
      if (parent >= 0) {
        node.origin = FromPose(link->parent_joint->parent_to_joint_origin_transform);
        node.zero_pose = nodes_[parent].zero_pose * node.origin;
      }
      index_[link->name] = static_cast<int>(nodes_.size());
      nodes_.push_back(node);
      for (auto child = link->child_links.rbegin(); child != link->child_links.rend(); ++child) {
        stack.emplace_back(*child, static_cast<int>(nodes_.size()) - 1);
      }
    }
    // urdfdom accepts a joint whose child is its own parent, or joints that close a loop: those
    // links hang from no root, and the tree above never reaches them.
    for (const urdf::LinkSharedPtr& link : all) {
      if (index_.count(link->name) == 0) {
        // The loop's links hold each other by shared_ptr (child_links): break it, or the model
        // is never freed.
        for (const urdf::LinkSharedPtr& each : all) each->child_links.clear();
        Fail("link " + link->name,
             "not connected to the root link " + root->name + " (its parent joints form a loop)");
      }
    }
    // Pre-order: a node's subtree ends where the next node outside it starts.
    for (int i = static_cast<int>(nodes_.size()) - 1; i >= 0; --i) {
      int end = i + 1;
      while (end < static_cast<int>(nodes_.size()) && IsDescendant(end, i))
        end = nodes_[end].subtree_end;
      nodes_[i].subtree_end = end;
    }
    skip_world_ = root->name == kWorldLink;
  }

  bool IsDescendant(int node, int ancestor) const {
    for (int k = node; k >= 0; k = nodes_[k].parent) {
      if (k == ancestor) return true;
    }
    return false;
  }

  void BuildChain() {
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
    tool_node_ = index_.at(tool->name);
    for (int k = tool_node_; k >= 0; k = nodes_[k].parent) nodes_[k].on_chain = true;
    if (skip_world_ && tool_node_ == 0) Fail("tool link " + tool->name, "is the world root");
    for (TreeNode& node : nodes_) {
      node.moves = node.parent >= 0 && node.on_chain && IsMovable(*node.link->parent_joint);
    }
    LockJointsOffTheChain();
    if (skip_world_) {
      for (const auto& joint : nodes_[0].link->child_joints) {
        if (joint->type != urdf::Joint::FIXED) {
          Fail("joint " + joint->name, JointTypeName(*joint) +
                                           " joint to the world root link, expected fixed (the "
                                           "arm's base stands still)");
        }
      }
      const urdf::Link& world = *nodes_[0].link;
      if (world.inertial || !world.visual_array.empty() || !world.collision_array.empty()) {
        Fail("link world",
             "the world root link must have no inertial, visual or collision "
             "(it stands for the simulator's world)");
      }
    }
  }

  /// Locks every revolute, continuous or prismatic joint off the root-to-tool path (fingers beyond
  /// the tool, a head pan on a side branch) at 0 or at its --lock value, the nearest limit when
  /// that is outside its range: the arm has exactly the chain's joints, as MoveIt's planning group
  /// would.
  void LockJointsOffTheChain() {
    std::map<std::string, double> values(options_.locked_joints.begin(),
                                         options_.locked_joints.end());
    std::vector<std::string> locked;
    for (TreeNode& node : nodes_) {
      if (node.parent < 0 || node.on_chain) continue;
      const urdf::Joint& joint = *node.link->parent_joint;
      if (joint.type == urdf::Joint::FIXED) continue;
      const bool beyond_tool = IsDescendant(index_.at(node.link->name), tool_node_);
      const std::string where = beyond_tool ? "beyond the tool link " + arm_.tool_link
                                            : "on a side branch off the chain from " +
                                                  arm_.root_link + " to " + arm_.tool_link;
      const bool lockable = IsMovable(joint) || joint.type == urdf::Joint::PRISMATIC;
      if (!lockable) {
        Fail("joint " + joint.name, JointTypeName(joint) + " joint " + where +
                                        ", expected fixed, revolute, continuous or prismatic "
                                        "joints off the chain (those are locked)");
      }
      const auto given = values.find(joint.name);
      double value = given == values.end() ? 0.0 : given->second;
      if (given != values.end()) values.erase(given);
      if (joint.type != urdf::Joint::CONTINUOUS && joint.limits &&
          joint.limits->lower < joint.limits->upper) {
        value = std::clamp(value, joint.limits->lower, joint.limits->upper);
      }
      const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
      if (!axis.allFinite() || axis.norm() < 1e-12) {
        Fail("joint " + joint.name, "axis must be a finite non-zero vector");
      }
      if (value != 0.0) {
        Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
        if (joint.type == urdf::Joint::PRISMATIC) {
          motion.translation() = value * axis.normalized();
        } else {
          motion.linear() = Eigen::AngleAxisd(value, axis.normalized()).toRotationMatrix();
        }
        node.origin = node.origin * motion;
        node.locked_off_zero = true;
      }
      locked.push_back(joint.name + " = " + FormatExactNumber(value));
    }
    if (!values.empty()) {
      throw InputError(kCommandLine, "--lock",
                       "no joint " + values.begin()->first + " off the chain from " +
                           arm_.root_link + " to " + arm_.tool_link + " (only those are locked)");
    }
    for (size_t i = 1; i < nodes_.size(); ++i) {
      nodes_[i].zero_pose = nodes_[nodes_[i].parent].zero_pose * nodes_[i].origin;
    }
    if (!locked.empty()) {
      arm_.notes.push_back(path_ + ": locked " + std::to_string(locked.size()) +
                           " joints off the chain from " + arm_.root_link + " to " +
                           arm_.tool_link + " (--lock NAME=VALUE sets one): " + Join(locked));
    }
  }

  // Why a count of the chain's joints leaves out the URDF's other joints.
  static constexpr const char* kJointsOffTheChain =
      "; joints off this chain, prismatic ones too, are locked and not counted";

  void CheckJoints() {
    std::vector<int> path;
    for (int k = tool_node_; k > 0; k = nodes_[k].parent) path.push_back(k);
    std::reverse(path.begin(), path.end());
    for (int k : path) {
      const urdf::JointConstSharedPtr joint = nodes_[k].link->parent_joint;
      if (joint->type == urdf::Joint::FIXED) continue;
      if (!IsMovable(*joint)) {
        Fail("joint " + joint->name,
             JointTypeName(*joint) + " joint on the chain from " + arm_.root_link + " to " +
                 arm_.tool_link +
                 ", expected revolute or continuous (off the chain, prismatic joints are locked)");
      }
      movable_joints_.push_back(joint);
    }
    const size_t count = movable_joints_.size();
    if (count < static_cast<size_t>(kMinImportedArmJoints)) {
      Fail("chain", std::to_string(count) + " revolute or continuous joints from " +
                        arm_.root_link + " to " + arm_.tool_link + ", expected at least " +
                        std::to_string(kMinImportedArmJoints) + kJointsOffTheChain);
    }
    if (count > static_cast<size_t>(world::kMaxArmDof)) {
      Fail("chain", std::to_string(count) + " revolute or continuous joints from " +
                        arm_.root_link + " to " + arm_.tool_link + ", expected at most " +
                        std::to_string(world::kMaxArmDof) +
                        " (the simulator's arm vectors hold that many)" + kJointsOffTheChain);
    }
    CheckPerJoint(options_.armature, "--armature", static_cast<int>(count));
    CheckPerJoint(options_.damping, "--damping", static_cast<int>(count));
    arm_.joints.resize(count);
    for (size_t i = 0; i < count; ++i) {
      const urdf::Joint& joint = *movable_joints_[i];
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
      if (out.continuous) {
        // A continuous joint turns without end; the servo's reference needs finite bounds.
        out.lower = -options_.continuous_range;
        out.upper = options_.continuous_range;
      } else {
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

  void CheckLinks() {
    for (TreeNode& node : nodes_) {
      const urdf::Link& link = *node.link;
      const std::string field = "link " + link.name;
      const bool moves = node.moves;
      if (link.inertial) {
        const urdf::Inertial& in = *link.inertial;
        const Eigen::Matrix<double, 7, 1> values = (Eigen::Matrix<double, 7, 1>() << in.mass,
                                                    in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz)
                                                       .finished();
        if (!values.allFinite() || in.mass < 0.0)
          Fail(field, "inertial mass and inertia must be finite, mass ≥ 0");
        Eigen::Matrix3d I_com;
        I_com << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
        const Eigen::Matrix3d R = FromPose(in.origin).linear();
        node.inertial.mass = in.mass;
        node.inertial.com =
            Eigen::Vector3d(in.origin.position.x, in.origin.position.y, in.origin.position.z);
        node.inertial.inertia = R * I_com * R.transpose();
        if (!node.inertial.com.allFinite() || !node.inertial.inertia.allFinite()) {
          Fail(field, "inertial origin must be finite");
        }
        const double scale = std::max(node.inertial.inertia.cwiseAbs().maxCoeff(), 1e-300);
        if (!IsPositiveDefinite(node.inertial.inertia, -1e-9 * scale)) {
          Fail(field, "inertia tensor has a negative principal moment");
        }
      }
      if (moves && !(node.inertial.mass > 0.0)) {
        Fail(field,
             "moved by joint " + link.parent_joint->name + " but has no <inertial> with mass > 0");
      }
      if (moves && !IsPositiveDefinite(node.inertial.inertia, kNegligibleInertia)) {
        Fail(field, "moved by joint " + link.parent_joint->name +
                        " but its inertia tensor is singular (principal moments must be > " +
                        FormatExactNumber(kNegligibleInertia) + " kg·m²)");
      }
      for (const auto& visual : link.visual_array) CheckGeometry(field, visual->geometry);
      for (const auto& collision : link.collision_array) CheckGeometry(field, collision->geometry);
    }
    if (!empty_geometry_links_.empty()) {
      arm_.notes.push_back(path_ + ": skipped " + std::to_string(empty_geometry_.size()) +
                           " zero-size boxes, spheres or cylinders (nothing to draw or collide) "
                           "of links " +
                           Join(empty_geometry_links_));
    }
  }

  /// Records a box, sphere or cylinder with a size of 0 and none negative (a placeholder visual,
  /// a disc of length 0): it has no volume, nothing to draw or collide, and is left out.
  bool SkipIfEmpty(const std::string& field, const urdf::GeometrySharedPtr& geometry,
                   const std::vector<double>& sizes) {
    const bool empty = std::all_of(sizes.begin(), sizes.end(),
                                   [](double x) { return x >= 0.0 && std::isfinite(x); }) &&
                       std::any_of(sizes.begin(), sizes.end(), [](double x) { return x == 0.0; });
    if (!empty) return false;
    empty_geometry_.insert(geometry.get());
    const std::string link = field.substr(field.find(' ') + 1);
    if (std::find(empty_geometry_links_.begin(), empty_geometry_links_.end(), link) ==
        empty_geometry_links_.end()) {
      empty_geometry_links_.push_back(link);
    }
    return true;
  }

  void CheckGeometry(const std::string& field, const urdf::GeometrySharedPtr& geometry) {
    if (!geometry) Fail(field, "a visual or collision element has no geometry");
    const auto positive = [](double x) { return x > 0.0 && std::isfinite(x); };
    switch (geometry->type) {
      case urdf::Geometry::SPHERE:
        if (SkipIfEmpty(field, geometry, {static_cast<const urdf::Sphere&>(*geometry).radius})) {
          break;
        }
        if (!positive(static_cast<const urdf::Sphere&>(*geometry).radius)) {
          Fail(field, "sphere radius must be finite and > 0");
        }
        break;
      case urdf::Geometry::BOX: {
        const urdf::Vector3& dim = static_cast<const urdf::Box&>(*geometry).dim;
        if (SkipIfEmpty(field, geometry, {dim.x, dim.y, dim.z})) break;
        if (!positive(dim.x) || !positive(dim.y) || !positive(dim.z)) {
          Fail(field, "box size must be finite and > 0");
        }
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cylinder = static_cast<const urdf::Cylinder&>(*geometry);
        if (SkipIfEmpty(field, geometry, {cylinder.radius, cylinder.length})) break;
        if (!positive(cylinder.radius) || !positive(cylinder.length)) {
          Fail(field, "cylinder radius and length must be finite and > 0, got radius " +
                          FormatExactNumber(cylinder.radius) + ", length " +
                          FormatExactNumber(cylinder.length));
        }
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& mesh = static_cast<const urdf::Mesh&>(*geometry);
        if (!positive(mesh.scale.x) || !positive(mesh.scale.y) || !positive(mesh.scale.z)) {
          Fail(field, "mesh " + mesh.filename + ": scale must be finite and > 0");
        }
        break;
      }
      default:
        Fail(field, "unknown geometry type");
    }
  }

  /// Resolves and reads every mesh once (per file and scale), naming the assets after their first
  /// use.
  void ReadMeshes() {
    namespace fs = std::filesystem;
    std::set<std::string> file_names;
    for (const TreeNode& node : nodes_) {
      const urdf::Link& link = *node.link;
      const auto read = [&](const urdf::GeometrySharedPtr& geometry, const std::string& use,
                            int k) {
        if (geometry->type != urdf::Geometry::MESH) return;
        const auto& mesh = static_cast<const urdf::Mesh&>(*geometry);
        fs::path file;
        MeshFile content;
        try {
          file = ResolveResource(mesh.filename, path_, options_.packages);
          content = ReadMeshForMujoco(file);
        } catch (const ResourceError& e) {
          const std::string where =
              file.empty() || file.string() == mesh.filename ? "" : " (" + file.string() + ")";
          Fail("link " + link.name, "mesh " + mesh.filename + where + ": " + e.what());
        }
        std::error_code error;
        const std::string key = fs::weakly_canonical(file, error).string() + "|" +
                                Vec3(Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z));
        if (mesh_assets_.count(key) > 0) {
          geometry_assets_[geometry.get()] = mesh_assets_.at(key);
          return;
        }
        std::string name = SafeFileName(link.name + "_" + use + "_" + std::to_string(k));
        while (!file_names.insert(name).second) name += "_";
        MeshAsset asset;
        asset.name = name;
        const std::string& reference = options_.mesh_reference_directory.empty()
                                           ? options_.mesh_directory
                                           : options_.mesh_reference_directory;
        asset.file = reference + "/" + name + content.extension;
        asset.scale = Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z);
        mesh_assets_[key] = asset;
        asset_order_.push_back(asset);
        geometry_assets_[geometry.get()] = asset;
        arm_.meshes.push_back(ImportedMesh{options_.mesh_directory + "/" + name + content.extension,
                                           std::move(content.bytes)});
      };
      int k = 0;
      for (const auto& visual : link.visual_array) read(visual->geometry, "visual", k++);
      k = 0;
      for (const auto& collision : link.collision_array)
        read(collision->geometry, "collision", k++);
    }
  }

  /// Merges, leaves first, each link on a fixed joint whose inertial MuJoCo cannot take (no mass,
  /// or a singular tensor as vendors give massless frames) into its parent.
  void MergeInertials() {
    std::vector<std::string> merged;
    for (int i = static_cast<int>(nodes_.size()) - 1; i > 0; --i) {
      TreeNode& node = nodes_[i];
      if (node.moves) continue;
      const bool has_inertial = node.inertial.mass > 0.0 || node.link->inertial;
      if (!has_inertial) continue;
      if (node.inertial.mass > 0.0 && IsPositiveDefinite(node.inertial.inertia, kNegligibleInertia))
        continue;
      TreeNode& parent = nodes_[node.parent];
      if (!(parent.parent < 0 && skip_world_)) {
        MergeInto(parent.inertial, node.inertial, node.origin);
      }
      node.inertial = BodyInertial();
      node.inertial.from_urdf_only = false;
      merged.push_back(node.link->name + " into " + parent.link->name);
    }
    if (!merged.empty()) {
      std::reverse(merged.begin(), merged.end());
      arm_.notes.push_back(path_ +
                           ": merged the inertials of massless or singular links on fixed "
                           "joints into their parents: " +
                           Join(merged));
    }
  }

  /// Every node's pose in the root frame with the chain joints at q (rad, root to tool).
  std::vector<Eigen::Isometry3d> PosesAt(const std::vector<double>& q) const {
    std::vector<Eigen::Isometry3d> poses(nodes_.size(), Eigen::Isometry3d::Identity());
    for (size_t i = 1; i < nodes_.size(); ++i) {
      const urdf::Joint& joint = *nodes_[i].link->parent_joint;
      poses[i] = poses[nodes_[i].parent] * nodes_[i].origin;
      if (!nodes_[i].moves) continue;
      for (size_t j = 0; j < arm_.joints.size(); ++j) {
        if (arm_.joints[j].name != joint.name) continue;
        const Eigen::Vector3d axis =
            Eigen::Vector3d(joint.axis.x, joint.axis.y, joint.axis.z).normalized();
        poses[i].rotate(Eigen::AngleAxisd(q[j], axis));
      }
    }
    return poses;
  }

  /// Every node's pose in the root frame with each chain joint at the middle of its range.
  std::vector<Eigen::Isometry3d> MidRangePoses() const {
    std::vector<double> q;
    for (const ImportedJoint& joint : arm_.joints) q.push_back(0.5 * (joint.lower + joint.upper));
    return PosesAt(q);
  }

  /// Node poses at kWorkspaceSamples postures drawn (seeded) over the joints' ranges, continuous
  /// joints within ±π.
  std::vector<std::vector<Eigen::Isometry3d>> WorkspacePoses() const {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<std::vector<Eigen::Isometry3d>> samples;
    std::vector<double> q(arm_.joints.size());
    for (int s = 0; s < kWorkspaceSamples; ++s) {
      for (size_t j = 0; j < q.size(); ++j) {
        const double low = std::max(arm_.joints[j].lower, -M_PI);
        const double high = std::min(arm_.joints[j].upper, M_PI);
        q[j] = low + (high - low) * unit(rng);
      }
      samples.push_back(PosesAt(q));
    }
    return samples;
  }

  /// The inertia (kg·m²) of the links distal to chain node `i` about its joint axis, the links at
  /// `poses`.
  double DistalInertia(int i, const std::vector<Eigen::Isometry3d>& poses) const {
    const urdf::Joint& joint = *nodes_[i].link->parent_joint;
    const Eigen::Isometry3d& pose = poses[i];
    const Eigen::Vector3d axis =
        pose.linear() * Eigen::Vector3d(joint.axis.x, joint.axis.y, joint.axis.z).normalized();
    const Eigen::Vector3d point = pose.translation();
    double inertia = 0.0;
    for (int k = i; k < nodes_[i].subtree_end; ++k) {
      const BodyInertial& in = nodes_[k].inertial;
      if (!(in.mass > 0.0)) continue;
      const Eigen::Matrix3d& R = poses[k].linear();
      const Eigen::Matrix3d I_root = R * in.inertia * R.transpose();
      const Eigen::Vector3d lever = (poses[k] * in.com - point).cross(axis);
      inertia += axis.dot(I_root * axis) + in.mass * lever.squaredNorm();
    }
    return inertia;
  }

  // The servo of each joint is tuned at the larger of its inertias at q = 0 and at mid-range: a
  // UR arm is stretched out at q = 0 (its largest base inertia; mid-range is q = 0 again), a
  // Panda-like arm bends at mid-range. An arm that stands upright at both (a KUKA iiwa or a
  // Kinova Gen3: symmetric ranges) has far more inertia when it reaches out: when the largest
  // inertia over the workspace exceeds that by more than kWorkspaceInertiaRatio, the servo is
  // tuned at the workspace's, so that its damping ratio and bandwidth stay within 1/√ratio of
  // the nominal ones at every posture (the joint is overdamped, not underdamped, elsewhere).
  void ComputeServos() {
    const double omega = 2.0 * M_PI * options_.servo_bandwidth_hz;
    std::vector<Eigen::Isometry3d> zero_poses;
    for (const TreeNode& node : nodes_) zero_poses.push_back(node.zero_pose);
    const std::vector<Eigen::Isometry3d> mid_poses = MidRangePoses();
    const std::vector<std::vector<Eigen::Isometry3d>> workspace = WorkspacePoses();
    std::vector<std::string> retuned;
    int joint_index = -1;
    for (int i = tool_node_; i > 0; i = nodes_[i].parent) {
      const urdf::Joint& joint = *nodes_[i].link->parent_joint;
      if (!nodes_[i].moves) continue;
      joint_index = -1;
      for (size_t j = 0; j < arm_.joints.size(); ++j) {
        if (arm_.joints[j].name == joint.name) joint_index = static_cast<int>(j);
      }
      PVSIM_THROW_UNLESS(joint_index >= 0, joint.name);
      double inertia = std::max(DistalInertia(i, zero_poses), DistalInertia(i, mid_poses));
      double largest = 0.0;
      for (const auto& poses : workspace) largest = std::max(largest, DistalInertia(i, poses));
      ImportedJoint& out = arm_.joints[joint_index];
      if (largest + out.armature > kWorkspaceInertiaRatio * (inertia + out.armature)) {
        inertia = largest;
        retuned.insert(retuned.begin(), joint.name);
      }
      out.nominal_inertia = inertia + out.armature;
      out.kp = RoundSignificant(out.nominal_inertia * omega * omega, 4);
      out.kv =
          RoundSignificant(2.0 * options_.servo_damping_ratio * out.nominal_inertia * omega, 4);
    }
    if (!retuned.empty()) {
      arm_.notes.push_back(path_ + ": servos of " + Join(retuned) +
                           " tuned at their largest inertia over the workspace (over " +
                           FormatExactNumber(kWorkspaceInertiaRatio) +
                           " times that at q = 0 and at mid-range)");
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
      case urdf::Geometry::MESH:
        return "type=\"mesh\" mesh=\"" + geometry_assets_.at(&geometry).name + "\"";
      default:
        PVSIM_THROW_UNLESS(false, "unknown geometry passed validation");
        return {};
    }
  }

  void WriteInertial(std::ostringstream& out, const TreeNode& node,
                     const std::string& indent) const {
    const urdf::Link& link = *node.link;
    const BodyInertial& inertial = node.inertial;
    const bool has_geometry = !link.visual_array.empty() || !link.collision_array.empty();
    if (!(inertial.mass > 0.0)) {
      if (has_geometry) {
        // A URDF link without mass is massless; MuJoCo would infer a mass from the (density 0)
        // geoms and reject it, so such a link gets a negligible explicit inertial instead.
        out << indent << "<inertial pos=\"0 0 0\" mass=\"" << FormatExactNumber(kNegligibleMass)
            << "\" diaginertia=\"" << FormatExactNumber(kNegligibleInertia) << " "
            << FormatExactNumber(kNegligibleInertia) << " " << FormatExactNumber(kNegligibleInertia)
            << "\"/>\n";
      }
      return;
    }
    Eigen::Matrix3d I = CleanTensor(inertial.inertia);
    if (!IsPositiveDefinite(I, kNegligibleInertia)) {
      // Only a body welded to the world gets here (moving links are checked, fixed ones merged
      // upward); its inertia has no effect, but MuJoCo needs positive principal moments.
      I += kNegligibleInertia * Eigen::Matrix3d::Identity();
    }
    out << indent << "<inertial pos=\"" << Vec3(inertial.com) << "\" mass=\""
        << FormatExactNumber(inertial.mass) << "\" fullinertia=\"" << FormatExactNumber(I(0, 0))
        << " " << FormatExactNumber(I(1, 1)) << " " << FormatExactNumber(I(2, 2)) << " "
        << FormatExactNumber(I(0, 1)) << " " << FormatExactNumber(I(0, 2)) << " "
        << FormatExactNumber(I(1, 2)) << "\"/>\n";
  }

  void WriteLinkContents(std::ostringstream& out, const TreeNode& node,
                         const std::string& indent) const {
    const urdf::Link& link = *node.link;
    WriteInertial(out, node, indent);
    if (node.moves) {
      const urdf::Joint& joint = *link.parent_joint;
      const ImportedJoint& params = FindJoint(joint.name);
      out << indent << "<joint name=\"" << joint.name << "\" type=\"hinge\" axis=\""
          << Vec3(Eigen::Vector3d(joint.axis.x, joint.axis.y, joint.axis.z).normalized()) << "\"";
      out << " limited=\"true\" range=\"" << FormatExactNumber(params.lower) << " "
          << FormatExactNumber(params.upper) << "\"";
      out << " damping=\"" << FormatExactNumber(params.damping) << "\" armature=\""
          << FormatExactNumber(params.armature) << "\"/>\n";
    }
    int k = 0;
    for (const auto& visual : link.visual_array) {
      if (empty_geometry_.count(visual->geometry.get()) > 0) {
        ++k;
        continue;
      }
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
      if (empty_geometry_.count(collision->geometry.get()) > 0) {
        ++k;
        continue;
      }
      out << indent << "<geom name=\"" << link.name << "_collision_" << k++ << "\" "
          << GeomAttributes(*collision->geometry) << UrdfPoseAttributes(collision->origin)
          << " group=\"3\" contype=\"2\" conaffinity=\"1\" density=\"0\"/>\n";
    }
    if (node.link->name == arm_.tool_link) WriteCamera(out, indent);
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

  /// Writes node i's body, its contents and its subtree (recursion depth ≤ kMaxLinks).
  void WriteBody(std::ostringstream& out, int i, const std::string& indent) const {
    const TreeNode& node = nodes_[i];
    const bool is_world = i == 0 && skip_world_;
    std::string inner = indent;
    if (!is_world) {
      out << indent << "<body name=\"" << node.link->name << "\"";
      if (node.locked_off_zero) {
        out << PoseAttributes(node.origin.translation(), Eigen::Quaterniond(node.origin.linear()));
      } else if (node.parent >= 0) {
        out << UrdfPoseAttributes(node.link->parent_joint->parent_to_joint_origin_transform);
      }
      out << ">\n";
      inner += "  ";
      WriteLinkContents(out, node, inner);
    }
    for (int child = i + 1; child < node.subtree_end; child = nodes_[child].subtree_end) {
      WriteBody(out, child, inner);
    }
    if (!is_world) out << indent << "</body>\n";
  }

  std::string WriteMjcf() const {
    const std::string source = std::filesystem::path(path_).filename().string();
    const Eigen::Vector3d& p = options_.camera_position;
    const Eigen::Vector3d& rpy = options_.camera_rpy;
    std::ostringstream out;
    out << kImportedMjcfHeader << source << " (tool link " << arm_.tool_link
        << "); do not edit: change the URDF or the options\n"
        << "     and regenerate (models/README.md). Camera mount x y z roll pitch yaw: " << Vec3(p)
        << " " << Vec3(rpy) << ";\n"
        << "     servos " << FormatExactNumber(options_.servo_bandwidth_hz) << " Hz, damping ratio "
        << FormatExactNumber(options_.servo_damping_ratio)
        << " at each joint's tuning inertia (docs/actuators.md); ctrl = reference angle (rad). "
           "-->\n";
    out << "<mujoco model=\"" << arm_.robot_name << "\">\n";
    out << "  <compiler angle=\"radian\"/>\n";
    if (!asset_order_.empty()) {
      out << "  <!-- MuJoCo reads mesh files relative to the folder of the main model file (the "
             "scene that\n       includes this file): regenerate with --scene-dir when it moves. "
             "-->\n";
      out << "  <asset>\n";
      for (const MeshAsset& asset : asset_order_) {
        out << "    <mesh name=\"" << asset.name << "\" file=\"" << asset.file << "\"";
        if (asset.scale != Eigen::Vector3d::Ones()) out << " scale=\"" << Vec3(asset.scale) << "\"";
        out << "/>\n";
      }
      out << "  </asset>\n";
    }
    out << "  <custom>\n";
    for (const ImportedJoint& joint : arm_.joints) {
      out << "    <numeric name=\"" << joint.name << "_velocity_limit\" data=\""
          << FormatExactNumber(joint.velocity) << "\"/>\n";
    }
    out << "  </custom>\n";
    out << "  <worldbody>\n";
    WriteBody(out, 0, "    ");
    out << "  </worldbody>\n";
    if (!excluded_.empty()) {
      out << "  <!-- Adjacent links, and links touching with the joints at 0, are not checked for "
             "collision. -->\n";
      out << "  <contact>\n";
      for (const auto& [a, b] : excluded_) {
        out << "    <exclude body1=\"" << a << "\" body2=\"" << b << "\"/>\n";
      }
      out << "  </contact>\n";
    }
    out << "  <actuator>\n";
    for (const ImportedJoint& joint : arm_.joints) {
      out << "    <general name=\"" << joint.name << "_servo\" joint=\"" << joint.name
          << "\" gaintype=\"fixed\" biastype=\"affine\" gainprm=\"" << FormatExactNumber(joint.kp)
          << "\" biasprm=\"0 " << FormatExactNumber(-joint.kp) << " "
          << FormatExactNumber(-joint.kv) << "\" forcelimited=\"true\" forcerange=\""
          << FormatExactNumber(-joint.effort) << " " << FormatExactNumber(joint.effort) << "\"";
      out << " ctrllimited=\"true\" ctrlrange=\"" << FormatExactNumber(joint.lower) << " "
          << FormatExactNumber(joint.upper) << "\"";
      out << "/>\n";
    }
    out << "  </actuator>\n";
    out << "</mujoco>\n";
    return out.str();
  }

  /// The MJCF bodies rigidly joined to node i's (across fixed and locked joints) that carry
  /// collision geoms, by name; the camera housing counts with the tool link.
  std::vector<std::string> CollidingWeldGroup(int i) const {
    while (i > 0 && !nodes_[i].moves) i = nodes_[i].parent;
    std::vector<std::string> bodies;
    std::vector<int> stack = {i};
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const urdf::Link& link = *nodes_[k].link;
      const bool is_world = k == 0 && skip_world_;
      const bool collides = std::any_of(
          link.collision_array.begin(), link.collision_array.end(),
          [this](const auto& c) { return empty_geometry_.count(c->geometry.get()) == 0; });
      if (collides && !is_world) bodies.push_back(link.name);
      if (k == tool_node_) bodies.push_back(std::string(kCameraName) + "_housing");
      for (int child = k + 1; child < nodes_[k].subtree_end; child = nodes_[child].subtree_end) {
        if (!nodes_[child].moves) stack.push_back(child);
      }
    }
    return bodies;
  }

  /// Adjacent links never collide, as in MoveIt: each link moved by a chain joint, and the links
  /// welded to it, are excluded from contact with the links welded to its parent. MuJoCo's own
  /// parent filter misses a parent welded to the world, and links joined through fixed joints.
  void ExcludeAdjacentContacts() {
    for (size_t i = 1; i < nodes_.size(); ++i) {
      if (!nodes_[i].moves) continue;
      const std::vector<std::string> child = CollidingWeldGroup(static_cast<int>(i));
      const std::vector<std::string> parent = CollidingWeldGroup(nodes_[i].parent);
      for (const std::string& a : parent) {
        for (const std::string& b : child) excluded_.emplace_back(a, b);
      }
    }
  }

  /// Excludes the pairs of links whose collision geoms touch with every joint at 0 (or its nearest
  /// limit), MoveIt's "default" pairs: vendor meshes of neighbouring links overlap by design.
  /// Returns whether it added any.
  bool ExcludeContactsAtRest(const std::string& mjcf) {
    mjModel* model = CompileWithMujoco(mjcf);
    for (int g = 0; g < model->ngeom; ++g) model->geom_conaffinity[g] |= model->geom_contype[g];
    mjData* data = mj_makeData(model);
    for (int j = 0; j < model->njnt; ++j) {
      const double* range = model->jnt_range + 2 * j;
      data->qpos[model->jnt_qposadr[j]] = std::clamp(0.0, range[0], range[1]);
    }
    mj_fwdPosition(model, data);
    std::set<std::pair<std::string, std::string>> touching;
    for (int c = 0; c < data->ncon; ++c) {
      const mjContact& contact = data->contact[c];
      if (contact.dist >= 0.0) continue;
      const int b1 = model->geom_bodyid[contact.geom1];
      const int b2 = model->geom_bodyid[contact.geom2];
      if (b1 == 0 || b2 == 0 || b1 == b2) continue;
      std::pair<std::string, std::string> pair(mj_id2name(model, mjOBJ_BODY, b1),
                                               mj_id2name(model, mjOBJ_BODY, b2));
      if (pair.second < pair.first) std::swap(pair.first, pair.second);
      touching.insert(pair);
    }
    mj_deleteData(data);
    mj_deleteModel(model);
    std::vector<std::string> added;
    for (const auto& [a, b] : touching) {
      const auto same = [&a = a, &b = b](const std::pair<std::string, std::string>& p) {
        return (p.first == a && p.second == b) || (p.first == b && p.second == a);
      };
      if (std::any_of(excluded_.begin(), excluded_.end(), same)) continue;
      excluded_.emplace_back(a, b);
      added.push_back(a + " / " + b);
    }
    if (!added.empty()) {
      arm_.notes.push_back(path_ + ": excluded from collision checks " +
                           std::to_string(added.size()) +
                           " pairs of links whose collision geoms touch with the joints at 0 "
                           "(MoveIt's convention): " +
                           Join(added));
    }
    return !added.empty();
  }

  void CheckWithMujoco(const std::string& mjcf) const { mj_deleteModel(CompileWithMujoco(mjcf)); }

  /// Compiles the generated text and its meshes with MuJoCo through a virtual file system, so that
  /// a model MuJoCo would reject (a non-physical inertia, a mesh it cannot use) fails here, naming
  /// MuJoCo's reason. The caller deletes the model.
  mjModel* CompileWithMujoco(const std::string& mjcf) const {
    mjVFS vfs;
    mj_defaultVFS(&vfs);
    const auto add = [&vfs](const std::string& name, const std::string& bytes) {
      if (mj_makeEmptyFileVFS(&vfs, name.c_str(), static_cast<int>(bytes.size())) != 0) {
        mj_deleteVFS(&vfs);
        throw InternalError("MuJoCo's virtual file system refused " + name);
      }
      const int index = mj_findFileVFS(&vfs, name.c_str());
      std::copy(bytes.begin(), bytes.end(), static_cast<char*>(vfs.filedata[index]));
    };
    const char* name = "imported_arm.xml";
    add(name, mjcf);
    for (const ImportedMesh& mesh : arm_.meshes) add(mesh.path, mesh.bytes);
    char error[1024] = "";
    world::InstallMujocoMessageHandlers();
    mjModel* model = mj_loadXML(name, &vfs, error, sizeof(error));
    mj_deleteVFS(&vfs);
    if (!model) {
      std::string why = error;
      for (char& c : why) {
        if (c == '\n') c = ' ';
      }
      Fail("mjcf", "MuJoCo rejects the generated model: " + why);
    }
    return model;
  }

  /// A mesh asset of the MJCF.
  struct MeshAsset {
    std::string name;                                 // asset and file stem
    std::string file;                                 // as the MJCF names it: reference/name.ext
    Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // URDF scale
  };

  const std::string path_;
  const UrdfImportOptions& options_;
  urdf::ModelInterfaceSharedPtr model_;
  std::vector<TreeNode> nodes_;       // depth-first pre-order from the root
  std::map<std::string, int> index_;  // link name → index in nodes_
  int tool_node_ = 0;
  bool skip_world_ = false;  // the root is "world": its children go in <worldbody>
  std::vector<urdf::JointConstSharedPtr> movable_joints_;  // root to tool
  std::map<std::string, MeshAsset> mesh_assets_;           // by canonical file and scale
  std::map<const urdf::Geometry*, MeshAsset> geometry_assets_;
  std::vector<MeshAsset> asset_order_;                         // in order of first use
  std::vector<std::pair<std::string, std::string>> excluded_;  // body pairs never in contact
  std::set<const urdf::Geometry*> empty_geometry_;             // zero-size primitives, left out
  std::vector<std::string> empty_geometry_links_;              // their links, in order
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

namespace {

/// Creates `folder` and its missing parents, appending each one made to `created`.
void CreateFolders(const std::filesystem::path& folder, std::vector<std::filesystem::path>& created,
                   const std::string& named_path) {
  namespace fs = std::filesystem;
  std::vector<fs::path> missing;
  std::error_code error;
  for (fs::path at = folder; !at.empty() && !fs::exists(at, error); at = at.parent_path()) {
    missing.push_back(at);
    if (at == at.parent_path()) break;
  }
  for (auto at = missing.rbegin(); at != missing.rend(); ++at) {
    if (!fs::create_directory(*at, error) && error) break;
    created.push_back(*at);
  }
  if (!fs::is_directory(folder, error)) {
    throw InputError(named_path, "", "cannot create the mesh folder " + folder.string());
  }
}

}  // namespace

void WriteImportedArm(const ImportedArm& arm, const std::string& out_path) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::path(out_path).parent_path();
  // Every file is written under a temporary name before the first is renamed into place
  // (WriteFilesAtomically), and a failure also removes the folders this call made: a full disk
  // leaves neither an MJCF nor a partial mesh folder.
  std::vector<fs::path> created_folders;  // outermost first
  std::vector<OutputFile> files;
  try {
    for (const ImportedMesh& mesh : arm.meshes) {
      const fs::path file = folder / mesh.path;
      CreateFolders(file.parent_path(), created_folders, out_path);
      files.push_back({file.string(), mesh.bytes, "--out"});
    }
    files.push_back({out_path, arm.mjcf, "--out"});
    WriteFilesAtomically(files);
  } catch (const InputError&) {
    std::error_code ignored;
    if (!created_folders.empty()) fs::remove_all(created_folders.front(), ignored);
    throw;
  }
}

}  // namespace pvsim::import
