// The `pvsim` Python module: specs, whole runs, sweeps and step-wise episodes over the C++ stages.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/errors.h"
#include "episode/episode_runner.h"
#include "episode/scenario.h"
#include "outputs/run_episode.h"
#include "render/renderer.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"
#include "sweeps/sweep_directory.h"
#include "sweeps/sweep_record.h"
#include "sweeps/sweep_runner.h"
#include "world/camera_poses.h"
#include "world/world.h"

namespace py = pybind11;

namespace pvsim::python {
namespace {

constexpr const char* kDataDir = PVSIM_DATA_DIR;

// ---- Python values → spec overrides ----

// A Python value as the YAML text `--set key=VALUE` would carry, so that overrides given from
// Python meet exactly the command line's parsing and messages.
std::string YamlText(const py::handle& value) {
  if (value.is_none()) return "null";
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(value)) return py::str(value).cast<std::string>();
  if (py::isinstance<py::float_>(value)) {
    const double number = value.cast<double>();
    if (std::isnan(number)) return ".nan";
    if (std::isinf(number)) return number > 0 ? ".inf" : "-.inf";
    return py::repr(value).cast<std::string>();
  }
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::hasattr(value, "tolist")) return YamlText(value.attr("tolist")());  // numpy
  if (py::isinstance<py::dict>(value)) {
    std::string text = "{";
    for (const auto& item : value.cast<py::dict>()) {
      if (text.size() > 1) text += ", ";
      text += py::str(item.first).cast<std::string>() + ": " + YamlText(item.second);
    }
    return text + "}";
  }
  if (py::isinstance<py::sequence>(value)) {
    std::string text = "[";
    for (const py::handle item : value.cast<py::sequence>()) {
      if (text.size() > 1) text += ", ";
      text += YamlText(item);
    }
    return text + "]";
  }
  return py::str(value).cast<std::string>();
}

// `set` as --set arguments: a dict {key: value} or an iterable of "key=value" strings.
std::vector<std::string> SetArguments(const py::object& set) {
  std::vector<std::string> arguments;
  if (set.is_none()) return arguments;
  if (py::isinstance<py::str>(set)) return {set.cast<std::string>()};
  if (py::isinstance<py::dict>(set)) {
    const py::dict dict = set.cast<py::dict>();
    std::transform(dict.begin(), dict.end(), std::back_inserter(arguments), [](const auto& item) {
      return py::str(item.first).cast<std::string>() + "=" + YamlText(item.second);
    });
    return arguments;
  }
  std::transform(set.begin(), set.end(), std::back_inserter(arguments),
                 [](const py::handle item) { return py::str(item).cast<std::string>(); });
  return arguments;
}

// ---- YAML and JSON → Python ----

py::object FromYaml(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      py::dict dict;
      for (const auto& item : node) dict[py::str(item.first.Scalar())] = FromYaml(item.second);
      return std::move(dict);
    }
    case YAML::NodeType::Sequence: {
      py::list list;
      for (const auto& item : node) list.append(FromYaml(item));
      return std::move(list);
    }
    case YAML::NodeType::Scalar: {
      // The resolved spec writes booleans, integers and reals plainly; everything else is text.
      const std::string& text = node.Scalar();
      if (node.Tag() != "!") {
        bool flag = false;
        if (YAML::convert<bool>::decode(node, flag) && text != "y" && text != "n") {
          return py::bool_(flag);
        }
        long long integer = 0;
        if (YAML::convert<long long>::decode(node, integer)) return py::int_(integer);
        double real = 0.0;
        if (YAML::convert<double>::decode(node, real)) return py::float_(real);
      }
      return py::str(text);
    }
    default:
      return py::none();
  }
}

py::object JsonLoads(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

// ---- Arrays ----

py::array_t<float> Float32Image(const Image& image) {
  py::array_t<float> array({image.rows(), image.cols()});
  auto view = array.mutable_unchecked<2>();
  for (Eigen::Index row = 0; row < image.rows(); ++row) {
    for (Eigen::Index column = 0; column < image.cols(); ++column) {
      view(row, column) = static_cast<float>(image(row, column));
    }
  }
  return array;
}

Eigen::Matrix4d Matrix(const Eigen::Isometry3d& pose) { return pose.matrix(); }

py::dict PoseErrorDict(const episode::PoseErrorReport& report) {
  py::dict dict;
  dict["translation_mm"] = Eigen::Vector3d(report.translation_mm);
  dict["rotation_deg"] = Eigen::Vector3d(report.rotation_deg);
  dict["translation_norm_mm"] = report.translation_norm_mm;
  dict["rotation_norm_deg"] = report.rotation_norm_deg;
  return dict;
}

py::dict ResultDict(const episode::EpisodeResult& result) {
  py::dict dict;
  dict["outcome"] = std::string(ToString(result.outcome));
  dict["passed"] = result.passed;
  dict["iterations"] = result.iterations;
  dict["detail"] = result.detail;
  dict["initial_error"] = PoseErrorDict(result.initial_error);
  dict["final_error"] = PoseErrorDict(result.final_error);
  dict["initial_error_norm"] = result.initial_error_norm;
  dict["final_error_norm"] = result.final_error_norm;
  py::dict timing;
  timing["render"] = result.timing_ms.render;
  timing["features"] = result.timing_ms.features;
  timing["control"] = result.timing_ms.control;
  timing["physics"] = result.timing_ms.physics;
  timing["total"] = result.timing_ms.total;
  dict["timing_ms"] = timing;
  dict["wall_time_s"] = result.wall_time_s;
  return dict;
}

Vector6d TwistFromPython(const py::object& twist) {
  // Only a flat sequence of 6 real numbers: a (2, 3) array or complex values are no twist.
  const py::array given = py::array::ensure(twist);
  const char kind = given ? given.dtype().kind() : 'O';
  if (!given || given.ndim() != 1 || given.size() != 6 || (kind != 'f' && kind != 'i' && kind != 'u')) {
    const std::string shape = given ? py::str(given.attr("shape")).cast<std::string>() : "?";
    throw py::value_error(
        "twist: expected 6 real values (v_x, v_y, v_z, w_x, w_y, w_z), got shape " + shape +
        " of dtype " + (given ? py::str(given.dtype()).cast<std::string>() : std::string("?")));
  }
  const py::array_t<double, py::array::c_style | py::array::forcecast> array(given);
  Vector6d v_c;
  for (int i = 0; i < 6; ++i) v_c[i] = array.data()[i];
  return v_c;
}

/// A 4x4 wTc that is a rigid transform: finite, its rotation orthonormal with determinant 1 (to
/// 1e-6) and its last row 0 0 0 1; a NaN, infinite or zero matrix rendered a black image.
Eigen::Matrix4d RigidPose(const py::object& pose) {
  const py::array given = py::array::ensure(pose);
  if (!given || given.ndim() != 2 || given.shape(0) != 4 || given.shape(1) != 4 ||
      given.dtype().kind() == 'c') {
    throw py::value_error("pose: expected 'desired', 'start' or a real 4x4 wTc");
  }
  const Eigen::Matrix4d matrix = given.cast<Eigen::Matrix4d>();
  const Eigen::Matrix3d rotation = matrix.topLeftCorner<3, 3>();
  const bool rigid =
      matrix.allFinite() && matrix.row(3) == Eigen::RowVector4d(0, 0, 0, 1) &&
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
      std::abs(rotation.determinant() - 1.0) < 1e-6;
  if (!rigid) {
    throw py::value_error(
        "pose: a 4x4 wTc must be finite, its rotation orthonormal with determinant 1 and its last "
        "row 0 0 0 1");
  }
  return matrix;
}

// ---- Specs ----

spec::EpisodeSpec LoadSpec(const std::optional<std::string>& path, const py::object& set) {
  const std::vector<std::string> arguments = SetArguments(set);
  return spec::LoadSpec(path.value_or(""), arguments, kDataDir);
}

spec::EpisodeSpec WithSet(const spec::EpisodeSpec& spec, const py::object& set) {
  std::map<std::string, YAML::Node> overrides;
  for (const std::string& argument : SetArguments(set)) {
    std::pair<std::string, YAML::Node> parsed = spec::ParseSetArgument(argument);
    overrides[parsed.first] = parsed.second;
  }
  return spec::ApplyOverrides(spec, overrides);
}

py::object SpecValue(const spec::EpisodeSpec& spec, const std::string& key) {
  YAML::Node node = YAML::Load(spec::WriteResolvedSpec(spec));
  std::stringstream parts(key);
  std::string part;
  while (std::getline(parts, part, '.')) {
    if (!node.IsMap() || !node[part]) throw py::key_error(key);
    node = node[part];
  }
  return FromYaml(node);
}

// ---- Episodes ----

constexpr const char* kOneThreadAtATime =
    "an Episode is used by one thread at a time: another thread is inside a call on it (step, "
    "reset, observe, render, close, ...); guard it with a lock or give each thread its own Episode";

class PyEpisode;

/// The live episodes and the calls in progress on them, so that the interpreter's exit closes every
/// renderer (OSMesa context) before the process tears OSMesa down, and only once no call is inside
/// one (a daemon thread stepping while the main thread exits deadlocked inside libOSMesa).
struct LiveEpisodes {
  std::mutex mutex;
  std::set<PyEpisode*> episodes;           // guarded by mutex
  std::atomic<int> calls_in_progress{0};   // outermost calls on any episode
  std::atomic<bool> exiting{false};        // set by CloseEpisodesAtExit; later calls raise
};
LiveEpisodes& Live() {
  static LiveEpisodes* live = new LiveEpisodes;  // outlives every episode, never destroyed
  return *live;
}

/// One episode with its own world, renderer (OSMesa context) and state.
class PyEpisode {
 public:
  explicit PyEpisode(const spec::EpisodeSpec& spec) : spec_(spec) {
    {
      py::gil_scoped_release release;
      world_ = std::make_unique<world::World>(spec::MakeWorldOptions(spec_));
      renderer_ = std::make_unique<render::Renderer>(world_->model());
      episode_ = std::make_unique<episode::Episode>(spec_, *world_, *renderer_);
      scratch_ = std::make_unique<world::WorldState>(*world_);
      extra_ = render::RenderedImages(world_->intrinsics().width, world_->intrinsics().height);
    }
    const std::lock_guard<std::mutex> lock(Live().mutex);
    Live().episodes.insert(this);
  }
  ~PyEpisode() {
    const std::lock_guard<std::mutex> lock(Live().mutex);
    Live().episodes.erase(this);
  }
  PyEpisode(const PyEpisode&) = delete;
  PyEpisode& operator=(const PyEpisode&) = delete;

  /// Holds the episode for one call from Python (calls within it, step's observe, pass): a call
  /// from a second thread meanwhile raises RuntimeError instead of racing it (a close() during a
  /// step() crashed; an observe() during a step() gave a wrong outcome).
  class OneCallAtATime {
   public:
    explicit OneCallAtATime(const PyEpisode& episode) : episode_(episode) {
      const std::thread::id self = std::this_thread::get_id();
      std::thread::id holder;
      if (!episode_.caller_.compare_exchange_strong(holder, self) && holder != self) {
        throw std::runtime_error(kOneThreadAtATime);
      }
      if (episode_.call_depth_++ == 0) {
        ++Live().calls_in_progress;
        if (Live().exiting.load()) {
          Release();
          throw std::runtime_error("the interpreter is exiting: pvsim has closed its episodes");
        }
      }
    }
    ~OneCallAtATime() { Release(); }
    OneCallAtATime(const OneCallAtATime&) = delete;
    OneCallAtATime& operator=(const OneCallAtATime&) = delete;

   private:
    void Release() {
      if (released_) return;
      released_ = true;
      if (--episode_.call_depth_ > 0) return;
      --Live().calls_in_progress;
      episode_.caller_.store(std::thread::id());
    }
    const PyEpisode& episode_;
    bool released_ = false;
  };

  /// Closes the episode without taking it (at the interpreter's exit, once no call is inside it).
  void CloseAtExit() {
    started_ = false;
    episode_.reset();
    scratch_.reset();
    renderer_.reset();
    world_.reset();
  }

  void Reset(const std::optional<std::int64_t>& seed) {
    const OneCallAtATime in_use(*this);
    Open();
    // As load_spec and --set check the key.
    if (seed && *seed < 0) {
      throw InputError("reset", "seed", "must be >= 0, got " + std::to_string(*seed));
    }
    py::gil_scoped_release release;
    if (seed && *seed != spec_.seed) {
      // The seed drives the episode's own draws (lighting): a new one needs a new episode. Built
      // before the old one goes, so that an error leaves the episode as it was.
      spec::EpisodeSpec seeded = spec_;
      seeded.seed = *seed;
      auto fresh = std::make_unique<episode::Episode>(seeded, *world_, *renderer_);
      episode_ = std::move(fresh);
      spec_ = seeded;
    }
    episode_->Reset();
    started_ = true;
  }

  py::tuple Step(const py::object& twist) {
    const OneCallAtATime in_use(*this);
    Started();
    if (episode_->done()) {
      throw std::runtime_error("the episode has stopped (" +
                               std::string(ToString(episode_->result().outcome)) +
                               "): call reset() to start again");
    }
    std::optional<Vector6d> v_c;
    if (!twist.is_none()) v_c = TwistFromPython(twist);
    bool stopped = false;
    {
      py::gil_scoped_release release;
      stopped = episode_->Step(v_c ? &*v_c : nullptr);
    }
    py::object outcome = py::none();
    if (stopped) outcome = py::str(ToString(episode_->result().outcome));
    return py::make_tuple(Observe(false), outcome);
  }

  py::dict Observe(bool depth) {
    const OneCallAtATime in_use(*this);
    Started();
    const render::RenderedImages& images = episode_->current_images();
    py::dict observation;
    observation["image"] = Float32Image(images.gray);
    // The episode renders depth only when its features use it; otherwise one depth-only render.
    if (spec_.features.depth == vision::DepthMode::kRendered) {
      observation["depth"] = Float32Image(images.depth);
    } else if (depth) {
      observation["depth"] = RenderDepth();
    } else {
      observation["depth"] = py::none();
    }
    const Eigen::Isometry3d w_T_cam = episode_->CameraPose();
    observation["camera_pose"] = Matrix(w_T_cam);
    observation["pose_error"] = Matrix(world::PoseError(episode_->scenario().w_T_desired, w_T_cam));
    const episode::IterationRecord& record = episode_->iteration_record();
    const episode::PoseErrorReport& report = record.pose_error;
    observation["translation_error_mm"] = Eigen::Vector3d(report.translation_mm);
    observation["rotation_error_deg"] = Eigen::Vector3d(report.rotation_deg);
    observation["q"] = Eigen::VectorXd(episode_->state().JointPositions(*world_));
    observation["qdot"] = Eigen::VectorXd(episode_->state().JointVelocities(*world_));
    observation["time"] = record.time_s;
    observation["iteration"] = record.servo.iteration;
    return observation;
  }

  py::dict Features() {
    const OneCallAtATime in_use(*this);
    Started();
    const servo::Servo& servo = episode_->servo();
    const vision::Feature& feature = servo.feature();
    py::dict features;
    features["s"] = Eigen::VectorXd(feature.features());
    features["s_star"] = Eigen::VectorXd(feature.desired_features());
    features["e"] = Eigen::VectorXd(feature.error());
    features["L"] = Eigen::MatrixXd(feature.interaction());
    features["law_iteration"] = servo.law_iteration();
    features["blur_sigma_px"] = servo.blur_sigma_px();
    return features;
  }

  py::array_t<float> Render(const py::object& pose) {
    const OneCallAtATime in_use(*this);
    Open();
    const mjModel* model = episode_->model();
    mjData* data = scratch_->data();
    if (py::isinstance<py::str>(pose)) {
      const std::string name = pose.cast<std::string>();
      if (name != "desired" && name != "start") {
        throw py::value_error("pose: expected 'desired', 'start' or a 4x4 wTc, got '" + name + "'");
      }
      const episode::Scenario& scenario = episode_->scenario();
      py::gil_scoped_release release;
      scratch_->SetJointPositions(*world_, name == "start" ? scenario.start.q : scenario.desired.q);
      mj_kinematics(model, data);
      mj_camlight(model, data);
      RenderScratch(model, data, nullptr);
    } else {
      const Eigen::Matrix4d matrix = RigidPose(pose);
      Eigen::Isometry3d w_T_cam;
      w_T_cam.matrix() = matrix;
      py::gil_scoped_release release;
      // A free camera at the pose: the arm stays where the episode's state has it.
      std::copy(episode_->state().data()->qpos, episode_->state().data()->qpos + model->nq,
                data->qpos);
      mj_kinematics(model, data);
      mj_camlight(model, data);
      RenderScratch(model, data, &w_T_cam);
    }
    return Float32Image(extra_.gray);
  }

  py::dict Result() const {
    const OneCallAtATime in_use(*this);
    Started();
    return ResultDict(episode_->result());
  }

  std::string LogCsv() const {
    const OneCallAtATime in_use(*this);
    Started();
    return episode_->log().ToCsv();
  }

  void Close() {
    const OneCallAtATime in_use(*this);
    py::gil_scoped_release release;
    CloseAtExit();
  }

  bool closed() const {
    const OneCallAtATime in_use(*this);
    return !episode_;
  }
  spec::EpisodeSpec spec() const {
    const OneCallAtATime in_use(*this);
    return spec_;
  }
  bool done() const {
    const OneCallAtATime in_use(*this);
    return !episode_ || episode_->done();
  }
  std::pair<int, int> image_size() const {
    const OneCallAtATime in_use(*this);
    Open();
    return {world_->intrinsics().height, world_->intrinsics().width};
  }

 private:
  void Open() const {
    if (!episode_) throw std::runtime_error("the episode is closed");
  }
  void Started() const {
    Open();
    if (!started_) throw std::runtime_error("call reset() first");
  }

  py::array_t<float> RenderDepth() {
    {
      py::gil_scoped_release release;
      const mjModel* model = episode_->model();
      mjData* data = scratch_->data();
      const mjData* state = episode_->state().data();
      std::copy(state->qpos, state->qpos + model->nq, data->qpos);
      mj_kinematics(model, data);
      mj_camlight(model, data);
      const Eigen::Isometry3d w_T_cam = episode_->CameraPose();  // the free camera's, too
      render::RenderRequest request;
      request.gray = false;
      request.depth = true;
      PlaceCamera(data, w_T_cam);
      renderer_->Render(model, data, world_->camera_id(), request, extra_);
    }
    return Float32Image(extra_.depth);
  }

  void PlaceCamera(mjData* data, const Eigen::Isometry3d& w_T_cam) const {
    const int id = world_->camera_id();
    Eigen::Map<Eigen::Vector3d>(data->cam_xpos + 3 * id) = w_T_cam.translation();
    // docs/conventions.md#frames: R_w_mjcam = R_w_cam · diag(1, −1, −1).
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->cam_xmat + 9 * id) =
        w_T_cam.linear() * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  }

  void RenderScratch(const mjModel* model, mjData* data, const Eigen::Isometry3d* w_T_cam) {
    if (w_T_cam) PlaceCamera(data, *w_T_cam);
    render::RenderRequest request;
    request.psf_sigma_px = spec_.camera.psf_sigma_px;
    renderer_->Render(model, data, world_->camera_id(), request, extra_);
  }

  spec::EpisodeSpec spec_;
  std::unique_ptr<world::World> world_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<episode::Episode> episode_;
  std::unique_ptr<world::WorldState> scratch_;  // renders away from the episode's state
  render::RenderedImages extra_;                // what render() and the extra depth render fill
  bool started_ = false;                        // reset() was called on this episode
  mutable std::atomic<std::thread::id> caller_{};  // the thread inside a call, or none
  mutable int call_depth_ = 0;                     // its nested calls; touched by caller_ only
};

/// Registered with atexit: waits (without the GIL) until no call is inside an episode, then closes
/// every live one; calls after it raise.
void CloseEpisodesAtExit() {
  LiveEpisodes& live = Live();
  live.exiting.store(true);
  {
    py::gil_scoped_release release;
    for (int waited_ms = 0; live.calls_in_progress.load() > 0 && waited_ms < 30000; ++waited_ms) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  if (live.calls_in_progress.load() > 0) return;  // a call that never ends: leave its episode be
  const std::lock_guard<std::mutex> lock(live.mutex);
  for (PyEpisode* episode : live.episodes) episode->CloseAtExit();
}

// ---- Whole runs and sweeps ----

std::atomic<bool> sigint_received{false};

void OnSigint(int) { sigint_received.store(true); }

/// While alive on Python's main thread, Ctrl-C stops the run in progress as it stops `pvsim run`
/// (Python's own handler cannot run while the call holds no GIL); Raise() then turns it into
/// KeyboardInterrupt. Elsewhere it does nothing: only the main thread receives Python's signals.
class CtrlC {
 public:
  CtrlC() {
    const py::module_ threading = py::module_::import("threading");
    active_ = threading.attr("current_thread")().is(threading.attr("main_thread")());
    if (active_) {
      sigint_received.store(false);
      previous_ = std::signal(SIGINT, OnSigint);
    }
  }
  ~CtrlC() { Restore(); }
  CtrlC(const CtrlC&) = delete;
  CtrlC& operator=(const CtrlC&) = delete;

  /// The flag the C++ loop watches (null when inactive).
  const std::atomic<bool>* flag() const { return active_ ? &sigint_received : nullptr; }

  /// Puts Python's handler back and raises KeyboardInterrupt if Ctrl-C came.
  void Raise() {
    Restore();
    if (sigint_received.exchange(false)) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
      throw py::error_already_set();
    }
  }

 private:
  void Restore() {
    if (active_) std::signal(SIGINT, previous_);
    active_ = false;
  }

  bool active_ = false;
  void (*previous_)(int) = SIG_DFL;
};

py::dict Run(const spec::EpisodeSpec& spec, const std::optional<std::string>& out, bool video) {
  outputs::EpisodeRunOutput output;
  CtrlC ctrl_c;
  {
    py::gil_scoped_release release;
    output = outputs::RunEpisode(spec, out.value_or(""), video, nullptr, ctrl_c.flag());
  }
  ctrl_c.Raise();  // after the run directory is written, as pvsim run writes it
  py::dict summary = JsonLoads(output.summary_json);
  if (!output.out_dir.empty()) summary["out_dir"] = output.out_dir;
  return summary;
}

std::string TemporaryFolder() {
  std::string pattern = (std::filesystem::temp_directory_path() / "pvsim-sweep-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("cannot create a temporary folder for the sweep");
  }
  return pattern;
}

py::list Sweep(const spec::EpisodeSpec& spec, int trials, std::int64_t seed, int jobs,
               const std::optional<std::string>& out, const std::string& shard) {
  sweeps::SweepOptions options;
  options.trials = trials;
  options.seed = seed;
  options.jobs = jobs;
  sweeps::ParseShard(shard, "sweep", "shard", options.shard_index, options.shard_count);
  const bool temporary = !out.has_value();
  options.out_dir = temporary ? TemporaryFolder() + "/sweep" : *out;
  const auto remove_temporary = [&] {
    if (temporary)
      std::filesystem::remove_all(std::filesystem::path(options.out_dir).parent_path());
  };
  std::vector<sweeps::TrialRecord> records;
  CtrlC ctrl_c;
  try {
    {
      py::gil_scoped_release release;
      sweeps::CheckSweepOptions(options);
      const sweeps::SweepReport report = sweeps::RunSweep(spec, options, nullptr, ctrl_c.flag());
      records = sweeps::ReadTrialRecords(options.out_dir + "/trials.jsonl", false);
      sweeps::SortRecords(records, report.controllers);
    }
    ctrl_c.Raise();  // the finished episodes stay recorded in `out`, for a rerun to resume
  } catch (...) {
    remove_temporary();
    throw;
  }
  remove_temporary();
  py::list list;
  for (const sweeps::TrialRecord& record : records) {
    list.append(JsonLoads(sweeps::TrialJsonLine(record)));
  }
  return list;
}

}  // namespace
}  // namespace pvsim::python

PYBIND11_MODULE(pvsim, m) {
  using namespace pvsim;
  using namespace pvsim::python;
  m.doc() = R"doc(pvsim: photometric visual servoing of a simulated 6-DoF arm (MuJoCo + OSMesa).

load_spec() reads a YAML spec as `pvsim run` does; run() runs one episode to its
outcome; Episode steps one, with the built-in law or a twist of your own; sweep()
runs a Monte-Carlo sweep. Units: metres, radians, seconds (mm and degrees where a
name says so); camera frame x right, y down, z forward; twists (v, w) in the
camera frame. docs/python.md has the whole API.)doc";
  m.attr("__version__") = PVSIM_VERSION;
  m.attr("DATA_DIR") = kDataDir;

  // A bare pointer, never released: a static py::object would be destroyed after the interpreter.
  static PyObject* const input_error =
      PyErr_NewExceptionWithDoc("pvsim.InputError",
                                R"doc(Bad input: a spec, scene, texture or override.

str(error) reads 'file: field: problem', as `pvsim` prints it (after 'pvsim: ');
the attributes file, field and problem hold the parts.)doc",
                                PyExc_ValueError, nullptr);
  if (input_error == nullptr) throw py::error_already_set();
  m.attr("InputError") = py::reinterpret_borrow<py::object>(input_error);
  py::register_exception_translator([](std::exception_ptr pointer) {
    try {
      if (pointer) std::rethrow_exception(pointer);
    } catch (const InputError& error) {
      // The parts as an input gave them, which need not be UTF-8 (a library's message may quote
      // one byte of a character): decoded with U+FFFD for what is not, as what() already is.
      const auto text = [](const std::string& part) {
        PyObject* decoded = PyUnicode_DecodeUTF8(part.data(), static_cast<Py_ssize_t>(part.size()),
                                                 "replace");
        if (decoded == nullptr) throw py::error_already_set();
        return py::reinterpret_steal<py::str>(decoded);
      };
      py::object instance = py::reinterpret_borrow<py::object>(input_error)(text(error.what()));
      instance.attr("file") = text(error.file());
      instance.attr("field") = text(error.field());
      instance.attr("problem") = text(error.problem());
      PyErr_SetObject(input_error, instance.ptr());
    }
  });

  py::class_<spec::EpisodeSpec>(m, "Spec",
                                R"doc(A resolved episode spec: every default filled in.

    spec = pvsim.load_spec('scenes/cases/small-pvs-camera.yaml')
    spec['control.lambda']                  # a dotted key -> 15
    faster = spec.with_set({'control.lambda': 30})
    text = spec.to_yaml()                    # what `pvsim run` writes as spec.yaml)doc")
      .def("to_yaml", &spec::WriteResolvedSpec, "The resolved spec as YAML text.")
      .def(
          "to_dict",
          [](const spec::EpisodeSpec& spec) {
            return FromYaml(YAML::Load(spec::WriteResolvedSpec(spec)));
          },
          "The resolved spec as nested dicts.")
      .def("__getitem__", &SpecValue, py::arg("key"),
           "The value of a dotted key, e.g. spec['start.translation'].")
      .def("with_set", &WithSet, py::arg("set"), R"doc(A copy with overrides applied.

`set` is {key: value} or ['key=value', ...], validated as `--set` is; relative
paths resolve against the working directory, then the repository.
Raises InputError naming '--set', the key and the problem.)doc")
      .def_property_readonly(
          "source", [](const spec::EpisodeSpec& spec) { return spec.source.label(); },
          "Where the spec came from: its file, or the embedded default.")
      .def_property_readonly(
          "seed", [](const spec::EpisodeSpec& spec) { return spec.seed; }, "The spec's seed.")
      .def("__repr__", [](const spec::EpisodeSpec& spec) {
        return "<pvsim.Spec " + spec.source.label() + ", " +
               std::string(ToString(spec.features.type)) + " features, " +
               std::string(ToString(spec.motion.mode)) + " motion>";
      });

  m.def("load_spec", &LoadSpec, py::arg("path") = py::none(), py::arg("set") = py::none(),
        R"doc(Loads a spec as `pvsim run [path] --set key=value ...` does.

path: a YAML spec (None: the embedded default episode).
set:  overrides, {key: value} (each value written as YAML, e.g. [0.01, 0, 0]) or
      ['key=value', ...]; applied in order, every other key defaulted.
Relative paths resolve against the spec's folder, then the repository.
Raises InputError with the command line's message (file, field, problem).)doc");

  m.def("run", &Run, py::arg("spec"), py::arg("out") = py::none(), py::arg("video") = false,
        R"doc(Runs one episode to its outcome, as `pvsim run` does (the same code).

Returns summary.json as a dict: outcome, passed, iterations, final_error
{translation_mm, rotation_deg, ...}, timing_ms, wall_time_s, ...
out:   a run directory to write (spec.yaml, log.csv, summary.json; 'out_dir'
       is added to the dict); None writes nothing.
video: also write video.mp4 (needs out).
The GIL is released while the episode runs. Ctrl-C ends it as 'interrupted'
(the run directory is still written), then raises KeyboardInterrupt.)doc");

  m.def("sweep", &Sweep, py::arg("spec"), py::arg("trials"), py::arg("seed"), py::arg("jobs") = 1,
        py::arg("out") = py::none(), py::arg("shard") = "0/1",
        R"doc(Runs a Monte-Carlo sweep, as `pvsim sweep` does; returns its trial records.

Every controller of the spec's sweep section runs on the same draws of start
offsets (and lighting); the records (the lines of trials.jsonl, as dicts) come
sorted by trial, then controller.
out:   the sweep folder to keep (a rerun with the same arguments resumes it);
       None: a temporary folder, removed afterwards.
jobs:  workers, each with its own renderer: forked processes, or threads once this
       process has rendered.  shard: 'i/n'.
The GIL is released while the sweep runs. Ctrl-C keeps the finished episodes
(in out, for a rerun) and raises KeyboardInterrupt.)doc");

  py::class_<PyEpisode>(m, "Episode",
                        R"doc(One closed-loop episode, driven step by step from Python.

    with pvsim.Episode(pvsim.load_spec('scenes/cases/small-pvs-camera.yaml')) as ep:
        ep.reset()
        outcome = None
        while outcome is None:
            f = ep.features()            # s, s_star, e, L of the spec's feature
            v = my_law(f['L'], f['e'])   # camera twist (v, w), camera frame
            obs, outcome = ep.step(v)    # or ep.step() for the built-in law
        print(ep.result()['final_error'])

reset() senses iteration 0 (lights, render, features, stop rules); each step()
acts on the iteration sensed last, moves one control period and senses the
next, exactly as `pvsim run` does (with step() its log.csv is the same).
An Episode owns its world, state and off-screen renderer (an OSMesa context):
several may live in one process, each used by one thread at a time (a call while
another thread is inside one raises RuntimeError); rendering,
features and physics release the GIL, so episodes in threads run in parallel.)doc")
      .def(py::init<const spec::EpisodeSpec&>(), py::arg("spec"),
           R"doc(Solves the desired and start poses, renders I* under nominal light and
builds the feature, the law and the motion. Raises InputError when a pose is
unreachable.)doc")
      .def("reset", &PyEpisode::Reset, py::arg("seed") = py::none(),
           R"doc(Puts the arm (or camera) at the start pose and senses iteration 0.

A seed other than the episode's rebuilds it with that seed (it drives the
lighting draws); None keeps the seed.)doc")
      .def("step", &PyEpisode::Step, py::arg("twist") = py::none(),
           R"doc(Acts on the iteration sensed last, moves one period, senses the next.

twist: None runs the built-in control law; a 6-vector (v_x, v_y, v_z in m/s,
       w_x, w_y, w_z in rad/s, camera frame) is mapped through the arm's
       Jacobian and the spec's motion mode (camera, kinematic or dynamic).
Returns (observation, outcome): observe(depth=False) of the new iteration, and
the outcome string ('converged', 'max_iterations', ...) once a stop rule fired,
else None. Raises RuntimeError before reset() and after the stop.)doc")
      .def("observe", &PyEpisode::Observe, py::arg("depth") = true,
           R"doc(The iteration sensed last, as a dict.

image       HxW float32 gray levels in [0, 255] (the servo's camera, its PSF)
depth       HxW float32 metric depth along the optical axis, m (depth=False:
            None unless the features render it anyway)
camera_pose 4x4 wTc, world frame, CV camera axes
pose_error  4x4 c*Tc; translation_error_mm and rotation_error_deg (theta-u)
q, qdot     the arm's N joints (6 to 12), rad and rad/s
time        s of episode time; iteration: its index)doc")
      .def("features", &PyEpisode::Features,
           R"doc(The spec's feature at the iteration sensed last, as a dict.

s, s_star, e = s - s_star (N values), L (N x 6 interaction matrix, de/dt = L v),
law_iteration (the gain schedule's iteration in the current phase) and
blur_sigma_px (the scale-space stage in force; 0: the sharp image).)doc")
      .def("render", &PyEpisode::Render, py::arg("pose") = "desired",
           R"doc(The wrist camera's gray image (HxW float32) at another pose.

pose: 'desired' or 'start' (the arm at those joint angles), or a 4x4 wTc (a
free camera there). Under the episode's current lights and camera PSF; the
episode's own state is left as it is.)doc")
      .def("result", &PyEpisode::Result,
           R"doc(The episode's result: outcome, passed, iterations, initial and final
pose errors, feature error norms and per-iteration timing medians; final once
step() returned an outcome.)doc")
      .def("log_csv", &PyEpisode::LogCsv, "The episode's log.csv so far, one row per iteration.")
      .def("close", &PyEpisode::Close, "Frees the renderer (OSMesa context), state and world now.")
      .def_property_readonly("closed", &PyEpisode::closed, "Whether close() was called.")
      .def_property_readonly("done", &PyEpisode::done,
                             "True once a stop rule fired (or before reset()).")
      .def_property_readonly("spec", &PyEpisode::spec, "The episode's spec (with its seed).")
      .def_property_readonly("image_shape", &PyEpisode::image_size, "(H, W) of the camera image.")
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](PyEpisode& episode, const py::args&) { episode.Close(); });
  py::module_::import("atexit").attr("register")(py::cpp_function(&CloseEpisodesAtExit));
}
