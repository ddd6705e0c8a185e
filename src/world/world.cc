// Loading the scene, resolving names and limits once, and the per-episode MuJoCo state.
#include "world/world.h"

#include <opencv2/imgproc.hpp>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <utility>

#include "core/errors.h"
#include "world/arm_scene.h"
#include "world/texture_image.h"

namespace pvsim::world {
namespace {

std::string Join(const std::vector<std::string>& names) {
  std::string joined;
  for (const std::string& name : names) joined += (joined.empty() ? "" : ", ") + name;
  return joined.empty() ? std::string("none") : joined;
}

std::vector<std::string> ObjectNames(const mjModel* model, mjtObj type, int count) {
  std::vector<std::string> names;
  for (int id = 0; id < count; ++id) {
    const char* name = mj_id2name(model, type, id);
    names.emplace_back(name ? name : "(unnamed)");
  }
  return names;
}

// Set while this thread loads a scene: the first MuJoCo warning of the load.
thread_local std::string* load_warning = nullptr;

void OnMujocoWarning(const char* message) {
  if (load_warning) {
    if (load_warning->empty()) *load_warning = message;
    return;
  }
  // An unstable simulation warns at every step: the first few say it.
  constexpr int kShown = 5;
  static std::atomic<int> count{0};
  const int seen = count.fetch_add(1);
  if (seen < kShown) std::fprintf(stderr, "pvsim: MuJoCo warning: %s\n", message);
  if (seen == kShown) std::fprintf(stderr, "pvsim: further MuJoCo warnings are not shown\n");
}

[[noreturn]] void OnMujocoError(const char* message) {
  std::fprintf(stderr, "pvsim: MuJoCo error: %s\n", message);
  std::_Exit(2);  // MuJoCo cannot continue after an error, and C frames cannot carry an exception
}

// The name of a composed scene inside the VFS (MuJoCo looks files up there by their name alone).
constexpr char kComposedSceneName[] = "pvsim-scene-with-arm.xml";

struct VfsDeleter {
  void operator()(mjVFS* vfs) const {
    mj_deleteVFS(vfs);
    delete vfs;
  }
};

// Loads `path` (from `vfs` first when given); errors name `label` and `field`.
UniqueMjModel LoadModel(const std::string& path, const mjVFS* vfs, const std::string& label,
                        const std::string& field) {
  InstallMujocoMessageHandlers();
  char error[1024] = "";
  std::string warning;
  load_warning = &warning;
  UniqueMjModel model(mj_loadXML(path.c_str(), vfs, error, sizeof(error)));
  load_warning = nullptr;
  // MuJoCo reads a NaN in the XML, warns, and simulates NaN from then on.
  if (model && warning.find("NaN") != std::string::npos) {
    throw InputError(label, field, "MuJoCo: " + warning);
  }
  if (model && !warning.empty())
    std::fprintf(stderr, "pvsim: MuJoCo warning: %s\n", warning.c_str());
  if (!model) {
    std::string message(error);
    for (char& c : message) {
      if (c == '\n') c = ' ';
    }
    throw InputError(label, field, "MuJoCo cannot load the scene: " + message);
  }
  return model;
}

std::string ReadText(const std::string& path, const std::string& label, const std::string& field) {
  std::ifstream in(path, std::ios::binary);
  if (!std::filesystem::is_regular_file(path) || !in) {
    throw InputError(label, field, "cannot read " + path);
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// MuJoCo reads the files a scene or an arm names itself, whole and without pvsim's checks: each
// one is checked first (a loop of symbolic links said "resource not found"; a mesh had no size
// cap). `folder` is the main file's, against which MuJoCo resolves every relative path; a missing
// file is left to MuJoCo's message. Includes are followed to a depth of 8.
void CheckModelFiles(const std::string& mjcf_text, const std::filesystem::path& folder,
                     const std::string& label, const std::string& field,
                     const std::string& mesh_dir = "", const std::string& texture_dir = "",
                     int depth = 0) {
  for (const ModelFile& file : ModelFiles(mjcf_text, mesh_dir, texture_dir)) {
    const std::filesystem::path path = (folder / file.path).lexically_normal();
    const auto fail = [&](const std::string& problem) {
      throw InputError(label, field, path.string() + " (" + (file.include ? "an include" : "an asset") + " of the MJCF) " + problem);
    };
    std::error_code error;
    const std::filesystem::file_status status = std::filesystem::status(path, error);
    if (error == std::errc::too_many_symbolic_link_levels) fail("is a loop of symbolic links");
    if (!std::filesystem::exists(status)) continue;
    if (!std::filesystem::is_regular_file(status)) fail("is not a regular file");
    const std::uintmax_t cap = file.include ? kMaxModelIncludeBytes : kMaxModelAssetBytes;
    if (std::filesystem::file_size(path, error) > cap) {
      fail("is larger than " + std::to_string(cap >> 20) + " MiB");
    }
    if (file.include && depth < 8) {
      CheckModelFiles(ReadText(path.string(), label, field), folder, label, field, mesh_dir,
                      texture_dir, depth + 1);
    }
  }
}

// The scene of `options`, with its arm replaced when options.arm_path names one; `home_qpos`
// receives the qpos of the scene's `home` key in that case (the swap drops the keyframe).
UniqueMjModel LoadScene(const WorldOptions& options, std::vector<double>& home_qpos) {
  const std::string& scene = options.scene_path;
  if (!std::filesystem::is_regular_file(scene)) {
    throw InputError(scene, "", "scene file not found");
  }
  if (options.arm_path.empty()) {
    CheckModelFiles(ReadText(scene, scene, ""), std::filesystem::path(scene).parent_path(), scene,
                    "");
    return LoadModel(scene, nullptr, scene, "");
  }
  const std::string spec = options.FileOf("arm");
  const std::filesystem::path arm = std::filesystem::absolute(options.arm_path).lexically_normal();
  ReadText(arm.string(), spec, "arm");  // a missing arm is named as given, not as an include error
  const ArmScene composed =
      ComposeArmScene(ReadText(scene, spec, "scene"), arm.filename().string(), scene, spec);
  home_qpos = composed.home_qpos;
  CheckModelFiles(composed.text, arm.parent_path(), spec, "arm");
  // Read from memory as a file of the arm's folder: the arm and its meshes resolve as they do for
  // the arm file alone.
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const int size = static_cast<int>(composed.text.size());
  PVSIM_THROW_UNLESS(mj_makeEmptyFileVFS(vfs.get(), kComposedSceneName, size) == 0, size);
  const int file = mj_findFileVFS(vfs.get(), kComposedSceneName);
  PVSIM_THROW_UNLESS(file >= 0, kComposedSceneName);
  std::memcpy(vfs->filedata[file], composed.text.data(), composed.text.size());
  try {
    return LoadModel((arm.parent_path() / kComposedSceneName).string(), vfs.get(), spec, "arm");
  } catch (const InputError& error) {
    throw InputError(
        spec, "arm",
        "the scene " + scene + " with the arm " + options.arm_path + ": " + error.problem());
  }
}

// Replaces the pixels of a 2-D texture with an image file, resampled to the texture's authored
// size.
void ReplaceTexture(mjModel* model, int texture_id, const std::string& image_path,
                    const std::string& spec_file) {
  const cv::Mat image = ReadTextureImage(image_path, spec_file);
  const int width = model->tex_width[texture_id];
  const int height = model->tex_height[texture_id];
  cv::Mat resized;
  const bool shrinking = image.cols > width || image.rows > height;
  cv::resize(image, resized, cv::Size(width, height), 0, 0,
             shrinking ? cv::INTER_AREA : cv::INTER_CUBIC);
  unsigned char* destination = model->tex_rgb + model->tex_adr[texture_id];
  for (int row = 0; row < height; ++row) {
    std::copy(resized.ptr<unsigned char>(row), resized.ptr<unsigned char>(row) + 3 * width,
              destination + 3 * width * row);
  }
}

// The renderer allocates its buffers at the off-screen buffer's size: one beyond
// kMaxOffscreenSide is refused before anything is allocated (MuJoCo's own check comes after the
// allocations, as "Offscreen framebuffer is not complete").
void CheckOffscreenBuffer(const mjModel* model, const std::string& scene,
                          const WorldOptions& options) {
  const int width = model->vis.global.offwidth;
  const int height = model->vis.global.offheight;
  if (width > kMaxOffscreenSide || height > kMaxOffscreenSide) {
    throw InputError(scene, width > kMaxOffscreenSide ? "visual/global offwidth" : "visual/global offheight",
                     "the off-screen buffer " + std::to_string(width) + "×" +
                         std::to_string(height) + " px is larger than the renderer's " +
                         std::to_string(kMaxOffscreenSide) + " px a side");
  }
  if (options.min_offscreen_width > kMaxOffscreenSide ||
      options.min_offscreen_height > kMaxOffscreenSide) {
    throw InputError(scene, "min_offscreen_width",
                     "an off-screen buffer of " + std::to_string(options.min_offscreen_width) +
                         "×" + std::to_string(options.min_offscreen_height) +
                         " px was asked for, more than the renderer's " +
                         std::to_string(kMaxOffscreenSide) + " px a side");
  }
}

double CustomNumeric(const mjModel* model, const std::string& name, double fallback) {
  const int id = mj_name2id(model, mjOBJ_NUMERIC, name.c_str());
  if (id < 0 || model->numeric_size[id] < 1) return fallback;
  return model->numeric_data[model->numeric_adr[id]];
}

}  // namespace

void InstallMujocoMessageHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = OnMujocoWarning;
    mju_user_error = OnMujocoError;
  });
}

std::string WorldOptions::FileOf(std::string_view field) const {
  return FileOfField(field_files, field, spec_file.empty() ? scene_path : spec_file);
}

World::World(const WorldOptions& options) : options_(options) {
  std::vector<double> scene_home_qpos;
  model_ = LoadScene(options_, scene_home_qpos);
  const std::string& scene = options_.scene_path;
  ConfigureModel(scene);
  FindTarget(scene);
  FindArm(scene);
  PlaceArmBase();
  SetUpCollisionCheckAndHome(scene_home_qpos);
}

void World::PlaceArmBase() {
  const ArmBaseOptions& base = options_.arm_base;
  if (!base.moves()) return;
  mjModel* m = model_.get();
  const int root = m->body_rootid[m->jnt_bodyid[joint_ids_.front()]];
  PVSIM_THROW_UNLESS(root > 0, root);
  const Eigen::Vector3d rpy = base.rpy_deg * (M_PI / 180.0);
  const Eigen::Quaterniond rotation(Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()));
  Eigen::Map<Eigen::Vector3d> position(m->body_pos + 3 * root);
  mjtNum* quat = m->body_quat + 4 * root;  // w, x, y, z
  const Eigen::Quaterniond placed =
      (rotation * Eigen::Quaterniond(quat[0], quat[1], quat[2], quat[3])).normalized();
  position = rotation * position + base.translation;
  quat[0] = placed.w();
  quat[1] = placed.x();
  quat[2] = placed.y();
  quat[3] = placed.z();
  // The compiled constants that depend on the bodies' poses at qpos0 (cameras' and lights'
  // reference positions among them) follow the moved base.
  const UniqueMjData data(mj_makeData(m));
  mj_setConst(m, data.get());
}

void World::ConfigureModel(const std::string& scene) {
  mjModel* m = model_.get();
  camera_id_ = mj_name2id(m, mjOBJ_CAMERA, options_.camera.name.c_str());
  if (camera_id_ < 0 && !options_.arm_path.empty() && options_.camera.name == CameraOptions{}.name) {
    // The wrist camera belongs to the arm: an arm file without it is the arm's fault.
    throw InputError(options_.FileOf("arm"), "arm",
                     options_.arm_path + " has no camera '" + options_.camera.name +
                         "' (the scene with it has: " +
                         Join(ObjectNames(m, mjOBJ_CAMERA, m->ncam)) + "); add <camera name=\"" +
                         options_.camera.name +
                         "\" quat=\"0 1 0 0\"/> to its tool body, looking along the tool's z "
                         "axis, as pvsim import-urdf writes it");
  }
  if (camera_id_ < 0) {
    throw InputError(options_.FileOf("camera.name"), "camera.name",
                     "no camera '" + options_.camera.name + "' in " + scene +
                         " (cameras: " + Join(ObjectNames(m, mjOBJ_CAMERA, m->ncam)) + ")");
  }
  if (options_.camera.width < 16 || options_.camera.height < 16) {
    throw InputError(options_.FileOf("camera.width"), "camera.width",
                     "image must be at least 16×16 px");
  }
  CheckOffscreenBuffer(m, scene, options_);
  m->vis.global.offwidth = std::max(m->vis.global.offwidth, options_.min_offscreen_width);
  m->vis.global.offheight = std::max(m->vis.global.offheight, options_.min_offscreen_height);
  if (options_.offscreen_samples >= 0) m->vis.quality.offsamples = options_.offscreen_samples;
  if (options_.timestep != 0.0) {
    if (!(options_.timestep > 0.0 && std::isfinite(options_.timestep))) {
      throw InputError(options_.FileOf("motion.timestep"), "motion.timestep", "must be > 0 s");
    }
    m->opt.timestep = options_.timestep;
  }
  if (options_.camera.width > m->vis.global.offwidth ||
      options_.camera.height > m->vis.global.offheight) {
    std::ostringstream problem;
    problem << options_.camera.width << "×" << options_.camera.height
            << " exceeds the off-screen buffer " << m->vis.global.offwidth << "×"
            << m->vis.global.offheight << " of " << scene << " (visual/global offwidth, offheight)";
    const char* field =
        options_.camera.width > m->vis.global.offwidth ? "camera.width" : "camera.height";
    throw InputError(options_.FileOf(field), field, problem.str());
  }
  if (options_.camera.fovy_deg != 0.0) {
    if (!(options_.camera.fovy_deg > 0.0 && options_.camera.fovy_deg < 170.0)) {
      throw InputError(options_.FileOf("camera.fovy_deg"), "camera.fovy_deg",
                       "must be in (0, 170) degrees");
    }
    m->cam_fovy[camera_id_] = options_.camera.fovy_deg;
  }
  intrinsics_ = Intrinsics::FromFovy(options_.camera.width, options_.camera.height,
                                     m->cam_fovy[camera_id_] * M_PI / 180.0);
}

void World::FindTarget(const std::string& scene) {
  mjModel* m = model_.get();
  target_body_id_ = mj_name2id(m, mjOBJ_BODY, options_.target_body.c_str());
  if (target_body_id_ < 0) {
    throw InputError(scene, "target", "no body named '" + options_.target_body + "'");
  }
  int target_geom = -1;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] == target_body_id_ &&
        (m->geom_type[g] == mjGEOM_PLANE || m->geom_type[g] == mjGEOM_BOX)) {
      target_geom = g;
      break;
    }
  }
  if (target_geom < 0)
    throw InputError(scene, "target", "the target body has no plane or box geom");
  target_half_size_ =
      Eigen::Vector2d(m->geom_size[3 * target_geom], m->geom_size[3 * target_geom + 1]);

  if (!options_.target.texture.empty()) {
    const int texture_id = mj_name2id(m, mjOBJ_TEXTURE, options_.target_texture.c_str());
    if (texture_id < 0 || m->tex_type[texture_id] != mjTEXTURE_2D) {
      throw InputError(scene, "target", "no 2-D texture named '" + options_.target_texture + "'");
    }
    ReplaceTexture(m, texture_id, options_.target.texture, options_.FileOf("target.texture"));
  }
}

void World::FindArm(const std::string& scene) {
  const mjModel* m = model_.get();
  // The arm: the scene's hinge joints in model order (the only joints it has).
  const std::string arm_file = options_.arm_path.empty() ? scene : options_.arm_path;
  for (int j = 0; j < m->njnt; ++j) {
    const std::string name = mj_id2name(m, mjOBJ_JOINT, j) ? mj_id2name(m, mjOBJ_JOINT, j) : "";
    if (m->jnt_type[j] != mjJNT_HINGE) {
      throw InputError(arm_file, "arm",
                       "only hinge joints are supported, joint '" + name + "' is not");
    }
    if (!m->jnt_limited[j]) throw InputError(arm_file, "arm", "joint '" + name + "' has no range");
    joint_ids_.push_back(j);
    qpos_addresses_.push_back(m->jnt_qposadr[j]);
    dof_addresses_.push_back(m->jnt_dofadr[j]);
    int actuator = -1;
    for (int a = 0; a < m->nu; ++a) {
      if (m->actuator_trntype[a] == mjTRN_JOINT && m->actuator_trnid[2 * a] == j) actuator = a;
    }
    actuator_ids_.push_back(actuator);
  }
  const int dof = arm_dof();
  if (dof < kMinArmDof || dof > kMaxArmDof) {
    throw InputError(arm_file, "arm",
                     "the servo loop drives arms of " + std::to_string(kMinArmDof) + " to " +
                         std::to_string(kMaxArmDof) + " hinge joints, found " +
                         std::to_string(dof));
  }
  lower_limits_.resize(dof);
  upper_limits_.resize(dof);
  velocity_limits_.resize(dof);
  for (int i = 0; i < dof; ++i) {
    const int j = joint_ids_[i];
    const char* name = mj_id2name(m, mjOBJ_JOINT, j);
    lower_limits_[i] = m->jnt_range[2 * j];
    upper_limits_[i] = m->jnt_range[2 * j + 1];
    velocity_limits_[i] = CustomNumeric(m, std::string(name ? name : "") + "_velocity_limit", M_PI);
  }
  // MuJoCo numbers a body after its parent, so one pass marks every body below an arm joint.
  std::vector<bool> moved(m->nbody, false);
  for (const int j : joint_ids_) moved[m->jnt_bodyid[j]] = true;
  for (int b = 1; b < m->nbody; ++b) moved[b] = moved[b] || moved[m->body_parentid[b]];
  for (int g = 0; g < m->ngeom; ++g) {
    if (moved[m->geom_bodyid[g]]) arm_geom_ids_.push_back(g);
  }
}

void World::SetUpCollisionCheckAndHome(const std::vector<double>& scene_home_qpos) {
  const mjModel* m = model_.get();
  const int dof = arm_dof();
  // Geoms that collide with the world (conaffinity bit 0) are made to collide with each other too.
  collision_check_model_.reset(mj_copyModel(nullptr, m));
  for (int g = 0; g < m->ngeom; ++g) {
    if (collision_check_model_->geom_contype[g] != 0) {
      collision_check_model_->geom_conaffinity[g] |= collision_check_model_->geom_contype[g];
    }
  }

  // The scene's `home` key, also when the arm was swapped if it fits the new arm; else mid-range.
  const int home_key = mj_name2id(m, mjOBJ_KEY, "home");
  home_ = 0.5 * (lower_limits_ + upper_limits_);
  if (home_key >= 0) {
    for (int i = 0; i < dof; ++i) home_[i] = m->key_qpos[home_key * m->nq + qpos_addresses_[i]];
  } else if (static_cast<int>(scene_home_qpos.size()) == m->nq) {
    for (int i = 0; i < dof; ++i) home_[i] = scene_home_qpos[qpos_addresses_[i]];
  }
  const std::vector<double>& given = options_.arm_home;
  if (given.empty()) return;
  if (static_cast<int>(given.size()) != dof) {
    throw InputError(options_.FileOf("arm_home"), "arm_home",
                     "expected " + std::to_string(dof) + " values (one per arm joint, rad), got " +
                         std::to_string(given.size()));
  }
  for (int i = 0; i < dof; ++i) {
    if (!(given[i] >= lower_limits_[i] && given[i] <= upper_limits_[i])) {
      std::ostringstream problem;
      problem << "value " << i << " (" << given[i] << " rad) is outside the joint's range ["
              << lower_limits_[i] << ", " << upper_limits_[i] << "]";
      throw InputError(options_.FileOf("arm_home"), "arm_home", problem.str());
    }
    home_[i] = given[i];
  }
}

int World::FindLight(const std::string& name, const std::string& field) const {
  const int id = mj_name2id(model_.get(), mjOBJ_LIGHT, name.c_str());
  if (id < 0) {
    throw InputError(options_.FileOf(field), field,
                     "no light '" + name + "' (lights: " + Join(LightNames()) + ")");
  }
  return id;
}

std::vector<std::string> World::LightNames() const {
  return ObjectNames(model_.get(), mjOBJ_LIGHT, model_->nlight);
}

WorldState::WorldState(const World& world) : data_(mj_makeData(world.model())) {
  PVSIM_THROW_UNLESS(data_ != nullptr, "mj_makeData failed");
  SetJointPositions(world, world.home());
}

void WorldState::SetJointPositions(const World& world, const JointVector& q) {
  PVSIM_THROW_UNLESS(q.size() == world.arm_dof(), q.size(), world.arm_dof());
  mjData* d = data_.get();
  for (int i = 0; i < world.arm_dof(); ++i) {
    d->qpos[world.qpos_addresses()[i]] = q[i];
    d->qvel[world.dof_addresses()[i]] = 0.0;
  }
  mj_kinematics(world.model(), d);
  mj_comPos(world.model(), d);
  mj_camlight(world.model(), d);
}

JointVector WorldState::JointPositions(const World& world) const {
  return ArmJointPositions(world, data_.get());
}

JointVector ArmJointPositions(const World& world, const mjData* data) {
  JointVector q(world.arm_dof());
  for (int i = 0; i < world.arm_dof(); ++i) q[i] = data->qpos[world.qpos_addresses()[i]];
  return q;
}

JointVector WorldState::JointVelocities(const World& world) const {
  JointVector qdot(world.arm_dof());
  for (int i = 0; i < world.arm_dof(); ++i) qdot[i] = data_->qvel[world.dof_addresses()[i]];
  return qdot;
}

Eigen::Isometry3d WorldState::CameraPose(const World& world) const {
  return CvCameraPose(data_.get(), world.camera_id());
}

Eigen::Isometry3d WorldState::TargetPose(const World& world) const {
  return BodyPose(data_.get(), world.target_body_id());
}

Eigen::Isometry3d CvCameraPose(const mjData* data, int camera_id) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R_w_mjcam(data->cam_xmat +
                                                                                 9 * camera_id);
  // docs/conventions.md#frames: R_w_cam = R_w_mjcam · diag(1, −1, −1).
  pose.linear() = R_w_mjcam * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  pose.translation() = Eigen::Map<const Eigen::Vector3d>(data->cam_xpos + 3 * camera_id);
  return pose;
}

Eigen::Isometry3d BodyPose(const mjData* data, int body_id) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->xmat + 9 * body_id);
  pose.translation() = Eigen::Map<const Eigen::Vector3d>(data->xpos + 3 * body_id);
  return pose;
}

}  // namespace pvsim::world
