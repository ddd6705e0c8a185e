// The simulated world: the MuJoCo scene (arm, target, lights) loaded once, and the per-episode
// state.
#pragma once

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/types.h"

namespace pvsim::world {

/// The fewest revolute joints an arm needs to place the camera anywhere (6) and the most the servo
/// loop drives. Arm vectors keep kMaxArmDof values inline: sized at run time, they never allocate.
inline constexpr int kMinArmDof = 6;
inline constexpr int kMaxArmDof = 12;
/// At most this many pixels on each side of the renderer's off-screen buffer (the scene's
/// visual/global offwidth and offheight, grown for a video's outside view). OSMesa's llvmpipe
/// allows 16384; 4096, the camera image's own cap, bounds the renderer's buffers (44 bytes a pixel
/// in pvsim's and MuJoCo's buffers, besides llvmpipe's own) to 0.74 GB.
inline constexpr int kMaxOffscreenSide = 4096;
/// At most this many bytes a mesh, texture, height field or skin file that a scene or an arm names
/// (MuJoCo reads it whole), and an MJCF file one of them includes.
inline constexpr std::uintmax_t kMaxModelAssetBytes = std::uintmax_t{256} << 20;
inline constexpr std::uintmax_t kMaxModelIncludeBytes = std::uintmax_t{64} << 20;
/// One value per arm joint (rad, rad/s, N·m), in model order; its size is World::arm_dof().
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxArmDof, 1>;
/// The camera Jacobian [jacp; jacr], 6 × arm_dof(), world-aligned.
using ArmJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxArmDof>;

/// The wrist camera (the spec's `camera` block): the MuJoCo camera by name, the image it renders
/// and its lens.
struct CameraOptions {
  std::string name = "wrist_camera";
  int width = 320;   // px
  int height = 240;  // px
  // The thesis camera: fy = 870 px at 240 rows, i.e. 2·atan(120/870) ≈ 15.71°; 0 keeps the
  // scene's.
  double fovy_deg = 2.0 * std::atan(120.0 / 870.0) * 180.0 / 3.14159265358979323846;
  // The lens blur that makes the rendered image's motion match L·v (docs/rendering.md), applied by
  // the renderer; equal to render::kDefaultCameraPsfSigmaPx (a test checks).
  double psf_sigma_px = 2.0;
};

/// The planar textured target (the spec's `target` block) and the desired depth Z* in front of it.
struct TargetOptions {
  std::string texture;  // image for the target; empty keeps the scene's (a flat gray)
  double depth = 0.8;   // m, Z*
};

/// Where the arm's base goes: its top body (the one welded to the world) moved by this transform,
/// in the world frame, from where the arm's file puts it.
struct ArmBaseOptions {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // m
  // deg, roll, pitch, yaw about the world's fixed x, y, z axes (URDF's rpy): R = Rz·Ry·Rx, about
  // the world's origin before the translation
  Eigen::Vector3d rpy_deg = Eigen::Vector3d::Zero();

  bool moves() const { return !translation.isZero(0.0) || !rpy_deg.isZero(0.0); }
};

/// What to load and how to adapt the scene: the arm, the camera to use and its image, the target's
/// texture, the physics step.
struct WorldOptions {
  std::string scene_path;  // MJCF scene file
  /// MJCF of an arm (as `pvsim import-urdf` writes it) that replaces the scene's own `<include>`d
  /// arm; empty keeps the scene's. Its meshes are read relative to its own folder.
  std::string arm_path;
  /// Joint angles (rad, one per arm joint, within its limits) that replace the scene's home
  /// configuration, where the IK starts; empty keeps the scene's `home` key, else mid-range.
  std::vector<double> arm_home;
  ArmBaseOptions arm_base;  // the arm's base placement (the scene's or the `arm` one)
  CameraOptions camera;
  TargetOptions target;
  double timestep = 0.0;                  // s, physics step (option.timestep); 0 keeps the scene's
  std::string target_body = "target";     // body of the target's frame (docs/conventions.md#frames)
  std::string target_texture = "target";  // the scene texture that `target.texture` replaces
  int min_offscreen_width = 0;   // px; grows the off-screen buffer (benchmarks, outside views)
  int min_offscreen_height = 0;  // px
  int offscreen_samples = -1;    // multisamples of the off-screen buffer; -1 keeps the scene's (0)
  std::string spec_file;         // named in input errors about camera.* and target.* fields
  std::map<std::string, std::string> field_files;  // those given elsewhere (`--set`): key → file

  /// The file an input error about `field` names: its entry of field_files, else spec_file, else
  /// the scene.
  std::string FileOf(std::string_view field) const;
};

/// Routes MuJoCo's warnings and errors to stderr (errors then exit 2) instead of its defaults,
/// which print to stdout and write MUJOCO_LOG.TXT into the working directory. Idempotent; World
/// calls it.
void InstallMujocoMessageHandlers();

struct MjModelDeleter {
  void operator()(mjModel* model) const { mj_deleteModel(model); }
};
struct MjDataDeleter {
  void operator()(mjData* data) const { mj_deleteData(data); }
};
using UniqueMjModel = std::unique_ptr<mjModel, MjModelDeleter>;
using UniqueMjData = std::unique_ptr<mjData, MjDataDeleter>;

/// The constant description of the scene: the mjModel and every id and limit resolved once by name.
class World {
 public:
  /// Loads the scene, applies the options and resolves names.
  /// @throws InputError naming the scene or spec file and the field at fault.
  explicit World(const WorldOptions& options);

  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const mjModel* model() const { return model_.get(); }
  /// The model with every collision pair enabled, arm against arm included (the arm's own model
  /// leaves self-collision off for simulation speed); for collision checks only.
  const mjModel* collision_check_model() const { return collision_check_model_.get(); }
  const WorldOptions& options() const { return options_; }
  const Intrinsics& intrinsics() const { return intrinsics_; }
  int camera_id() const { return camera_id_; }
  int camera_body_id() const { return model_->cam_bodyid[camera_id_]; }
  int target_body_id() const { return target_body_id_; }
  /// Number of arm joints N (kMinArmDof ≤ N ≤ kMaxArmDof): the size of every JointVector.
  int arm_dof() const { return static_cast<int>(joint_ids_.size()); }
  const std::vector<int>& joint_ids() const { return joint_ids_; }
  const std::vector<int>& qpos_addresses() const { return qpos_addresses_; }
  const std::vector<int>& dof_addresses() const { return dof_addresses_; }
  /// Actuator driving each arm joint, or -1 when the joint has none.
  const std::vector<int>& actuator_ids() const { return actuator_ids_; }
  const JointVector& lower_limits() const { return lower_limits_; }        // rad
  const JointVector& upper_limits() const { return upper_limits_; }        // rad
  const JointVector& velocity_limits() const { return velocity_limits_; }  // rad/s
  /// A collision-free configuration with the camera above the target, the IK's starting point.
  const JointVector& home() const { return home_; }
  /// The geoms the arm's joints move (their bodies lie below an arm joint), sorted: what a
  /// free-flying camera, which has no arm, leaves out of its images.
  const std::vector<int>& arm_geom_ids() const { return arm_geom_ids_; }
  /// Target half-sizes along its x (width) and y (height) axes, m.
  const Eigen::Vector2d& target_half_size() const { return target_half_size_; }

  /// The id of a named light. @throws InputError naming `field` when there is none.
  int FindLight(const std::string& name, const std::string& field) const;
  /// Names of every light in the scene, in id order.
  std::vector<std::string> LightNames() const;

 private:
  // The construction steps, in order; `scene` is the scene file. Errors about spec keys name the
  // file that gave the key (WorldOptions::FileOf).
  void ConfigureModel(const std::string& scene);
  void FindTarget(const std::string& scene);
  void FindArm(const std::string& scene);
  void PlaceArmBase();
  void SetUpCollisionCheckAndHome(const std::vector<double>& scene_home_qpos);

  WorldOptions options_;
  UniqueMjModel model_;
  UniqueMjModel collision_check_model_;
  Intrinsics intrinsics_;
  int camera_id_ = -1;
  int target_body_id_ = -1;
  std::vector<int> joint_ids_;       // N, the scene's hinge joints in model order
  std::vector<int> qpos_addresses_;  // N
  std::vector<int> dof_addresses_;   // N
  std::vector<int> actuator_ids_;    // N, -1 for none
  JointVector lower_limits_;         // N, rad
  JointVector upper_limits_;         // N, rad
  JointVector velocity_limits_;      // N, rad/s
  JointVector home_;                 // N, rad
  std::vector<int> arm_geom_ids_;    // sorted
  Eigen::Vector2d target_half_size_ = Eigen::Vector2d::Zero();
};

/// Everything that changes during an episode: one mjData (and, for light edits, a private model
/// copy).
class WorldState {
 public:
  /// Allocates the data and puts the arm at the world's home configuration.
  explicit WorldState(const World& world);

  WorldState(const WorldState&) = delete;
  WorldState& operator=(const WorldState&) = delete;

  mjData* data() { return data_.get(); }
  const mjData* data() const { return data_.get(); }

  /// Sets the arm's joint angles (rad, world.arm_dof() of them), zeroes velocities and recomputes
  /// positions-dependent quantities.
  void SetJointPositions(const World& world, const JointVector& q);
  JointVector JointPositions(const World& world) const;
  JointVector JointVelocities(const World& world) const;

  /// World pose of the camera in the CV convention (x right, y down, z forward), w_T_cam.
  Eigen::Isometry3d CameraPose(const World& world) const;
  /// World pose of the target frame, w_T_o.
  Eigen::Isometry3d TargetPose(const World& world) const;

 private:
  UniqueMjData data_;
};

/// World pose, CV convention, of camera `camera_id` from MuJoCo's cam_xpos/cam_xmat (−z forward, y
/// up).
Eigen::Isometry3d CvCameraPose(const mjData* data, int camera_id);

/// The arm's joint angles (rad) in `data`, arm order.
JointVector ArmJointPositions(const World& world, const mjData* data);

/// Pose of a body from xpos/xmat.
Eigen::Isometry3d BodyPose(const mjData* data, int body_id);

}  // namespace pvsim::world
