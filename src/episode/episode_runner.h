// One closed-loop episode: the plant (the render through the camera, the motion of the arm), the
// servo fed one image per iteration, the stop rules, the log and the result.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "control/motion.h"
#include "episode/episode_log.h"
#include "episode/iteration_record.h"
#include "episode/log_schema.h"
#include "episode/outcome.h"
#include "episode/scenario.h"
#include "render/camera_model.h"
#include "render/renderer.h"
#include "render/shutter.h"
#include "servo/servo.h"
#include "servo/stop_rules.h"
#include "spec/episode_spec.h"
#include "vision/frame.h"
#include "world/lighting.h"
#include "world/occluder.h"
#include "world/world.h"

namespace pvsim::episode {

/// The pose error of `w_T_current` with respect to `w_T_desired`.
PoseErrorReport MakePoseErrorReport(const Eigen::Isometry3d& w_T_desired,
                                    const Eigen::Isometry3d& w_T_current);

/// What observers (video, progress) see at the end of each iteration: its record and images as
/// rendered. Every pointer is valid during the OnIteration call only.
struct IterationView {
  const IterationRecord* record = nullptr;  // the iteration as logged
  const render::RenderedImages* current = nullptr;
  const GrayImage* desired = nullptr;
  const mjModel* model = nullptr;  // the episode's model (lights as rendered)
  // The state after this iteration's motion, i.e. what the next iteration renders (the last view:
  // the final state). Observers must not change it.
  mjData* data = nullptr;
};

/// Receives every iteration, e.g. to write a video or print progress; must not change the episode.
class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  virtual void OnIteration(const IterationView& view) = 0;
};

/// Everything one episode needs, sized at construction; Run() then allocates nothing per iteration.
///
/// One iteration k of the loop runs these phases, in this order (Sense() does 1–3, Step() 4 and
/// then 1–3 of k + 1, EndIteration() 5):
///
///   1. Sense: the lights of t = k·T (lighting.changes, presets), the render of I, and the servo's
///      s, e, L, H, g of I (illumination compensated, blurred as the scale-space stage says).
///   2. Schedule (inside servo::Servo::Update): the scale space moves to its next stage when the
///      servo is done with this one; then s* and the features are recomputed and the law restarts.
///   3. Judge: what the servo knows (‖e‖, its own camera step, coverage, a blocked joint) goes
///      into the StopHistory, and the stop rules (servo/stop_rules.h, a pure function of it) decide
///      whether to stop here, with which outcome.
///   4. Act (unless stopped): the servo's twist v_c (or the caller's), mapped to the joints by the
///      motion mode and applied over one control period T; a non-finite twist or state stops the
///      episode as a numerical failure.
///   5. Record: log row k (log_schema.h), the stage timings, the result on a stop, the observer.
///
/// The pseudocode of Run(), the same loop a step-wise caller drives:
/// @code
///   Reset();          // start pose, then phases 1–3 of iteration 0
///   while (!done())
///     Step();         // phase 4 of k, phase 5 of k, ++k, phases 1–3 of k (phase 5 if it stops)
///   return result();
/// @endcode
class Episode {
 public:
  /// Solves the desired and start poses, renders I* under nominal light, builds the servo
  /// (features, law) and the motion. `world` and `renderer` (made from world.model()) must outlive
  /// the episode.
  /// @throws InputError when a pose is unreachable or a spec value does not fit the scene.
  Episode(const spec::EpisodeSpec& spec, const world::World& world, render::Renderer& renderer);
  ~Episode();

  /// Runs the loop to its outcome from the start pose; runs again from the start when called again.
  /// `interrupt`, when set during the run, ends it as interrupted. The same as Reset(), then Step()
  /// until it returns true, then result().
  EpisodeResult Run(EpisodeObserver* observer = nullptr,
                    const std::atomic<bool>* interrupt = nullptr);

  /// Starts the loop from the start pose and senses iteration 0: lights, render, features, the
  /// scale-space stage and the stop rules (which may already stop it). Step-wise driving, e.g.
  /// from Python: Reset(), then Step() until it returns true.
  void Reset(EpisodeObserver* observer = nullptr, const std::atomic<bool>* interrupt = nullptr);

  /// Acts on the sensed iteration k with the law's twist or, when `v_c` is given, with that camera
  /// twist (camera frame, m/s and rad/s; mapped to the joints by the motion mode): moves one
  /// control period, logs row k, then senses iteration k + 1.
  /// @returns true once a stop rule fired (result() is then final).
  /// @throws InternalError before Reset() or after the episode stopped.
  bool Step(const Vector6d* v_c = nullptr);

  /// Whether the episode stopped (or was never Reset).
  bool done() const { return !loop_.started || loop_.decision.stop; }
  /// The outcome, errors and timings; complete once done().
  const EpisodeResult& result() const { return loop_.result; }
  /// The iteration sensed last (k 0 after Reset): its time, servo sample and pose error; its
  /// twist and motion once Step() acted on it.
  const IterationRecord& iteration_record() const { return loop_.record; }
  /// The images of the iteration sensed last (gray, and depth when the features use it).
  const render::RenderedImages& current_images() const { return current_; }
  /// The camera pose wTc (CV frame) of the episode's state, as rendered.
  Eigen::Isometry3d CameraPose() const;
  /// The episode's MuJoCo model (its own lights) and state; callers must not change them.
  const mjModel* model() const { return lighting_.model(); }
  const world::WorldState& state() const { return state_; }

  const EpisodeLog& log() const { return log_; }
  const GrayImage& desired_image() const { return desired_.gray; }
  const Scenario& scenario() const { return scenario_; }
  /// The servo: its features in force (the last stage's once the episode ran), the scale-space
  /// stage's blur, the gain schedule's iteration.
  const servo::Servo& servo() const { return servo_; }

 private:
  // The state of a loop between Reset() and its stop, kept across Step() calls.
  struct LoopState {
    bool started = false;
    std::chrono::steady_clock::time_point start;
    EpisodeObserver* observer = nullptr;
    const std::atomic<bool>* interrupt = nullptr;
    int k = 0;               // the iteration sensed last
    IterationRecord record;  // of iteration k
    Vector6d previous_step = Vector6d::Zero();
    // The camera's pose at each iteration's sensing (max_iterations + 1), as the arm's joints
    // measure it, and the capture iteration of the frame the servo got last: the camera's step
    // between two iterations (the log's step_mm, step_deg) and between two frames' captures.
    std::vector<Eigen::Isometry3d> sensed_poses;
    int previous_frame_iteration = 0;
    servo::StopHistory history;
    servo::StopDecision decision;
    double sense_ms = 0.0;  // phases 1–3 of iteration k
    EpisodeResult result;
    // Per iteration, ms (max_iterations + 1 each, allocated at construction).
    std::vector<double> render_ms, features_ms, control_ms, physics_ms, total_ms;
  };

  // Phases 1–3 of iteration loop_.k; when a stop rule fires, also its log row (phase 5).
  void Sense();
  // Phase 1's render through the camera model: current_ := the frame the features get at k.
  void Capture(int k);
  // One exposure of the wrist camera at the current state, episode time `time` (s), into `frame`.
  void RenderThroughCamera(render::RenderedImages& frame, double time);
  // The render of the scene as it is in `data` at episode time `time` (the occluder's), into
  // `images`.
  void RenderScene(render::RenderedImages& images, double time);
  // A frame exposed over time (camera.exposure_s, camera.readout_s): the shutter's renders at the
  // traced states before `time`, combined into `frame`; the state is then the present's again.
  void RenderOverExposure(render::RenderedImages& frame, double time);
  // Phase 5: the log row of iteration k, its timings, the result on a stop, the observer.
  void EndIteration(double control_ms, double physics_ms, double act_ms);
  // The servo's own evidence of being near the goal, from the last features.
  servo::NearEvidence NearGoalEvidence() const;
  void WriteLogRow(const IterationRecord& record);
  void Notify(EpisodeObserver& observer, const IterationRecord& record);

  spec::EpisodeSpec spec_;
  const world::World& world_;
  render::Renderer& renderer_;
  world::WorldState state_;
  Scenario scenario_;
  world::EpisodeLighting
      lighting_;  // owns the episode's model copy: light edits never reach the World
  servo::Servo servo_;  // features per stage, compensation, scale schedule, law
  std::unique_ptr<control::Motion> motion_;
  render::RenderedImages desired_;  // I* and its depth, nominal light, as the camera gives it
  render::RenderedImages current_;  // I of the current iteration, as the camera gave it
  render::CameraModel camera_model_;  // lens, sensor and noise stream
  world::MovingOccluder occluder_;    // inactive unless the spec sets occluder.share
  // The frames captured and not yet delivered (null: each iteration sees its own render).
  std::unique_ptr<render::FrameDelay> frame_delay_;
  int frame_iteration_ = 0;  // the iteration that captured current_
  // A frame exposed over time: its renders, the camera's recent path they are placed on, one
  // render's images and a state of the path (all empty or null for a frame of one instant).
  std::unique_ptr<render::ShutterSchedule> shutter_;
  std::unique_ptr<control::MotionTrace> trace_;
  render::RenderedImages subframe_;
  control::MotionTrace::Sample traced_state_;
  // I* and I resampled onto the pinhole grid (camera.undistort), the images the features see.
  GrayImage undistorted_desired_, undistorted_current_;  // height x width each, or empty
  // I* and I as the servo sees them: desired_ and current_ or their undistorted copies, with the
  // depth when the features use it.
  vision::Frame desired_frame_, current_frame_;
  render::RenderRequest request_;
  control::MotionReport motion_report_;  // of the last motion step
  std::vector<double> light_values_;  // the lights in force, logged each iteration
  LogSchema log_schema_;              // the log's columns for this arm and scene
  EpisodeLog log_;
  LoopState loop_;
};

}  // namespace pvsim::episode
