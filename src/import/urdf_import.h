// URDF → MJCF importer: validates the arm (six or more joints) of a URDF read by urdfdom (meshes,
// package:// paths, fixed side links) and writes it as includable MJCF with its meshes.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/types.h"
#include "import/urdf_resources.h"

namespace pvsim::world {

/// The fewest movable joints the importer accepts between the root and the tool link (a 6-DoF
/// camera pose needs six; more are redundant).
inline constexpr int kMinImportedArmJoints = 6;

/// Default armature per joint: reflected rotor inertia of a harmonic-drive servo, taken as
/// proportional to the joint's rated torque (kg·m² per N·m; gives 0.59 kg·m² at 330 N·m and 0.10
/// kg·m² at 56 N·m).
inline constexpr double kArmaturePerEffort = 1.8e-3;

/// Default viscous joint damping per joint when the URDF has no <dynamics damping>, proportional to
/// the rated torque (N·m·s/rad per N·m, i.e. seconds; 6.6 N·m·s/rad at 330 N·m).
inline constexpr double kDampingPerEffort = 0.02;

/// Importer settings; with tool_link = "tool0" the defaults produce the committed
/// models/ur10e/ur10e.xml.
struct UrdfImportOptions {
  std::string tool_link;  // link that carries the camera (e.g. tool0); required
  /// Origin of the CV camera frame (x right, y down, z forward) in the tool link's frame, m.
  Eigen::Vector3d camera_position = Eigen::Vector3d(0.0, 0.0, 0.05);
  /// Orientation of the CV camera frame in the tool frame: fixed-axis roll, pitch, yaw (rad), that
  /// is R_tool_cv = Rz(yaw)·Ry(pitch)·Rx(roll) as in URDF; zero puts the optical axis on the tool's
  /// +z.
  Eigen::Vector3d camera_rpy = Eigen::Vector3d::Zero();
  double camera_fovy_deg =
      15.71;  // vertical field of view of the thesis camera (fy = 870 px at 240 px)
  double servo_bandwidth_hz =
      10.0;  // natural frequency of each position servo at its nominal inertia
  double servo_damping_ratio = 1.0;  // damping ratio of each servo at its nominal inertia
  std::vector<double>
      armature;  // kg·m², one per joint root to tool; empty: kArmaturePerEffort·effort
  std::vector<double>
      damping;  // N·m·s/rad, one per joint; empty: URDF dynamics or kDampingPerEffort·effort
  PackageLocations packages;  // where package://NAME/... mesh addresses are looked up
  /// Folder of the mesh files, relative to the MJCF's folder (MuJoCo resolves mesh files against
  /// the folder of the main model file, so a scene including the arm must sit beside it).
  std::string mesh_directory = "meshes";
  /// The same folder as the scene that includes the MJCF will see it (its `file` attributes);
  /// empty: mesh_directory, i.e. the scene sits beside the MJCF.
  std::string mesh_reference_directory;
  double continuous_range = 2.0 * M_PI;  // rad; a continuous joint gets the range ±this
};

/// One movable joint of the imported chain with the servo parameters written for it.
struct ImportedJoint {
  std::string name;
  bool continuous = false;       // true: a URDF continuous joint, given ±continuous_range
  double lower = 0.0;            // rad
  double upper = 0.0;            // rad
  double effort = 0.0;           // N·m, the actuator's force limit
  double velocity = 0.0;         // rad/s, written as the custom numeric <name>_velocity_limit
  double armature = 0.0;         // kg·m²
  double damping = 0.0;          // N·m·s/rad
  double nominal_inertia = 0.0;  // kg·m², distal links about the axis at q = 0 or mid-range, the
                                 // larger, armature included
  double kp = 0.0;               // N·m/rad, servo stiffness (4 significant digits)
  double kv = 0.0;               // N·m·s/rad, servo velocity gain (4 significant digits)
};

/// A mesh file the MJCF refers to, to be written beside it.
struct ImportedMesh {
  std::string path;   // relative to the MJCF's folder: mesh_directory/NAME.stl or .obj
  std::string bytes;  // the file's content
};

/// The result of an import: the validated chain, the MJCF text and its meshes.
struct ImportedArm {
  std::string robot_name;
  std::string root_link;
  std::string tool_link;
  std::vector<ImportedJoint> joints;  // root to tool, at least kMinImportedArmJoints
  std::string mjcf;  // a full <mujoco> document holding only the arm, for <include file=...>
  std::vector<ImportedMesh> meshes;  // every mesh asset of the MJCF, each file once
  std::vector<std::string> notes;    // one-line remarks for the user (ignored tags, merged links)
};

/// Reads urdf_path with urdfdom, checks that the path from the root to options.tool_link holds
/// six or more revolute or continuous joints with finite limits, efforts and velocities and that
/// every other joint is fixed (side branches and links beyond the tool are kept as joint-less
/// bodies; a root link named "world" stands for MuJoCo's world body), and builds its MJCF: bodies,
/// hinge joints with range, damping and armature, inertials (a link on a fixed joint without mass
/// or with a singular inertia is merged into its parent), primitive and mesh geoms (meshes read,
/// or converted from COLLADA, by ReadMeshForMujoco), PD position servos ("<joint>_servo", ctrl =
/// reference angle), the camera "wrist_camera" and the site "wrist_camera_optical_centre" on the
/// tool link. Top-level tags other than link, joint and material are ignored with a note.
/// @throws InputError naming urdf_path (or "command line" for bad options), the field (the link or
/// joint) and the problem; mesh problems name the mesh's address and file.
ImportedArm ImportUrdf(const std::string& urdf_path, const UrdfImportOptions& options);

/// Writes arm.meshes into the folder of out_path, then arm.mjcf to out_path, each file atomically
/// (a temporary file renamed into place), so the MJCF never refers to a mesh not yet written.
/// @throws InputError when a file cannot be written.
void WriteImportedArm(const ImportedArm& arm, const std::string& out_path);

/// The shortest decimal text that reads back as exactly x (at most 17 significant digits; "-0" as
/// "0").
std::string FormatExactNumber(double x);

}  // namespace pvsim::world
