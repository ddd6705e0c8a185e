// The spec key table: one row per key drives loading, unknown-key checks, writing and the key
// listing.
#include "spec/spec_keys.h"

#include <algorithm>
#include <functional>
#include <iterator>
#include <optional>
#include <set>
#include <type_traits>
#include <utility>

#include "core/errors.h"

namespace pvsim {
namespace spec {
namespace internal {
namespace {

/// Builds a row from an accessor of the member (spec → T&) and the codec of T.
template <typename Accessor, typename T>
KeyRow MakeKey(const char* name, Accessor accessor, const Codec<T>& codec, const char* doc) {
  static_assert(std::is_same_v<std::decay_t<decltype(accessor(std::declval<EpisodeSpec&>()))>, T>,
                "the codec's type must match the member's type");
  KeyRow row;
  row.name = name;
  row.type = codec.type;
  row.doc = doc;
  row.read = [accessor, decode = codec.decode](const YAML::Node& node, const ReadContext& context,
                                               EpisodeSpec& spec) {
    accessor(spec) = decode(node, context);
  };
  row.emit = [accessor, emit = codec.emit](YAML::Emitter& out, const EpisodeSpec& spec) {
    emit(out, accessor(spec));
  };
  row.equal = [accessor](const EpisodeSpec& a, const EpisodeSpec& b) {
    return static_cast<bool>(accessor(a) == accessor(b));
  };
  return row;
}

// A key row whose dotted name is the member path itself, so that the two cannot drift apart.
#define PVSIM_SPEC_KEY(path, codec, doc) \
  MakeKey(                               \
      #path, [](auto& spec) -> auto& { return spec.path; }, codec, doc)
// A key row bound to a member of a stage struct whose name is not the key's (the mapping's
// max_damping is motion.dls_damping).
#define PVSIM_SPEC_KEY_AT(name, path, codec, doc) \
  MakeKey(                                        \
      name, [](auto& spec) -> auto& { return spec.path; }, codec, doc)

constexpr std::int64_t kMaxInt64 = std::numeric_limits<std::int64_t>::max();

Codec<int> EvenInt(int min, int max) {
  Codec<int> codec = Int(min, max);
  codec.type += ", even";
  codec.decode = [plain = codec.decode](const YAML::Node& node, const ReadContext& context) {
    const int value = plain(node, context);
    if (value % 2 != 0) context.Fail("must be even, got " + std::to_string(value));
    return value;
  };
  return codec;
}

Codec<std::vector<SweepController>> Controllers();

Codec<std::vector<double>> BlurSchedule() {
  Codec<std::vector<double>> codec = Numbers(Limits::Closed(0.0, 64.0));
  codec.type += ", strictly decreasing, ending at 0, at most " + std::to_string(kMaxScaleStages);
  codec.decode = [plain = codec.decode](const YAML::Node& node, const ReadContext& context) {
    if (node.IsSequence() && node.size() > static_cast<std::size_t>(kMaxScaleStages)) {
      context.Fail("at most " + std::to_string(kMaxScaleStages) + " stages, got " +
                   std::to_string(node.size()));
    }
    std::vector<double> sigmas = plain(node, context);
    if (sigmas.back() != 0.0) context.Fail("must end at 0 (the sharp image), got " + Echo(node));
    if (std::adjacent_find(sigmas.begin(), sigmas.end(), std::less_equal<>()) != sigmas.end())
      context.Fail("must be strictly decreasing, got " + Echo(node));
    return sigmas;
  };
  return codec;
}

// A list of numbers that may be empty ([]: not given).
Codec<std::vector<double>> NumbersOrNone() {
  Codec<std::vector<double>> codec = Numbers(Limits::Any());
  codec.type += ", or []";
  codec.decode = [plain = codec.decode](const YAML::Node& node, const ReadContext& context) {
    if (node.IsSequence() && node.size() == 0) return std::vector<double>();
    return plain(node, context);
  };
  return codec;
}

// The scene and the camera's optics.
std::vector<KeyRow> SceneKeys() {
  return {
      PVSIM_SPEC_KEY(seed, Int64(0, kMaxInt64), "seed of every random draw of the episode"),
      PVSIM_SPEC_KEY(scene, ExistingFile(), "MJCF scene: arm, wrist camera, target and lights"),
      PVSIM_SPEC_KEY(arm, OptionalExistingFile(),
                     "MJCF arm from pvsim import-urdf replacing the scene's included arm; \"\": "
                     "the scene's own"),
      PVSIM_SPEC_KEY(arm_home, NumbersOrNone(),
                     "joint angles (rad, one per arm joint) the IK of the desired pose starts "
                     "from; []: the scene's home key, else mid-range"),
      PVSIM_SPEC_KEY(arm_base.translation, Vector3(),
                     "the arm's base moved by this (m, world frame) from where its file puts it"),
      PVSIM_SPEC_KEY(arm_base.rpy_deg, Vector3(),
                     "and turned by roll, pitch, yaw (deg, about the world's x, y, z) first"),
      PVSIM_SPEC_KEY(camera.name, Name(), "MuJoCo camera rendered as the wrist view"),
      PVSIM_SPEC_KEY(camera.width, Int(16, 4096),
                     "image width (px), at most the scene's off-screen buffer (offwidth)"),
      PVSIM_SPEC_KEY(camera.height, Int(16, 4096),
                     "image height (px), at most the scene's off-screen buffer (offheight)"),
      PVSIM_SPEC_KEY(camera.fovy_deg, Real({0.0, 170.0, true, true}),
                     "vertical field of view (deg); default: fy = 870 px at 240 rows"),
      PVSIM_SPEC_KEY(camera.psf_sigma_px, Real(Limits::Closed(0.0, 10.0)),
                     "std of the camera's Gaussian point-spread function (px); 0: sharp"),
  };
}

// The camera model after the render (docs/camera.md), keys of the camera section still.
std::vector<KeyRow> CameraModelKeys() {
  const Limits positive = Limits::Positive();
  const Limits non_negative = Limits::NonNegative();
  return {
      PVSIM_SPEC_KEY_AT("camera.full_well_e", camera_model.full_well_e, Real(non_negative),
                        "electrons at saturation (gray 255); shot noise of g*full_well/255 e-; "
                        "0: none"),
      PVSIM_SPEC_KEY_AT("camera.gain", camera_model.gain, Real(positive),
                        "analogue gain: the sensor's mean output is gain * the rendered gray"),
      PVSIM_SPEC_KEY_AT("camera.read_noise_gray", camera_model.read_noise_gray,
                        Real(non_negative), "std of the read noise after the gain (gray levels)"),
      PVSIM_SPEC_KEY_AT("camera.quantize", camera_model.quantize, Bool(),
                        "round the sensor's output to integer gray levels in [0, 255] (8 bits)"),
      PVSIM_SPEC_KEY_AT("camera.latency_periods", camera_model.latency_periods, Int(0, 100),
                        "control periods from a frame's capture to the update that uses it"),
      PVSIM_SPEC_KEY_AT("camera.frame_every_periods", camera_model.frame_every_periods,
                        Int(1, 100), "control periods between two captures (the frame period)"),
      PVSIM_SPEC_KEY_AT("camera.distortion", camera_model.distortion, Distortion(),
                        "Brown-Conrady lens distortion, OpenCV's model; all 0: pinhole"),
      PVSIM_SPEC_KEY_AT("camera.desired_frames", camera_model.desired_frames, Int(0, 1000),
                        "I* is the mean of this many exposures (noise variance / this); 0: 16 "
                        "when the camera adds shot or read noise, else 1"),
      PVSIM_SPEC_KEY_AT("camera.undistort", camera_model.undistort, Bool(),
                        "resample the distorted image onto the pinhole grid before the features"),
      PVSIM_SPEC_KEY_AT("camera.auto_gain_target", camera_model.auto_gain_target,
                        Real(Limits::Closed(0.0, 255.0)),
                        "mean gray level an auto-gain loop holds the frames at; 0: fixed gain"),
      PVSIM_SPEC_KEY_AT("camera.auto_gain_frames", camera_model.auto_gain_frames, Real(positive),
                        "time constant of the auto-gain loop, in frames"),
      PVSIM_SPEC_KEY_AT("camera.exposure_s", camera_model.exposure_s,
                        Real(Limits::Closed(0.0, 1.0)),
                        "exposure time (s): a moving camera's frame is blurred over it; 0: an "
                        "instant"),
      PVSIM_SPEC_KEY_AT("camera.exposure_subframes", camera_model.exposure_subframes, Int(1, 256),
                        "renders averaged over the exposure"),
      PVSIM_SPEC_KEY_AT("camera.readout_s", camera_model.readout_s, Real(Limits::Closed(0.0, 1.0)),
                        "rolling shutter: time (s) from the top row's exposure to the bottom "
                        "row's; 0: global shutter"),
      PVSIM_SPEC_KEY_AT("camera.readout_bands", camera_model.readout_bands, Int(1, 4096),
                        "row bands of the rolling shutter, each rendered at its middle row's time"),
  };
}

// The target and the start offset.
std::vector<KeyRow> TargetAndStartKeys() {
  const Limits positive = Limits::Positive();
  return {
      PVSIM_SPEC_KEY(target.texture, ExistingFile(), "image on the planar target"),
      PVSIM_SPEC_KEY(target.depth, Real(positive),
                     "Z*, depth of the target in the desired camera (m)"),
      PVSIM_SPEC_KEY(start.translation, Vector3(), "start offset t (m), read as start.frame says"),
      PVSIM_SPEC_KEY(start.rotation_deg, Vector3(),
                     "start offset r (deg), read as start.rotation says"),
      PVSIM_SPEC_KEY(start.frame, Enum<OffsetFrame>(),
                     "object: c0To = [R(r) | (tx, ty, Z*+tz)]; camera: c*Tc0 = [R(r) | t]"),
      PVSIM_SPEC_KEY(start.rotation, Enum<RotationConvention>(),
                     "rxyz: R(r) = Rx*Ry*Rz; thetau: r is a theta-u vector"),
  };
}

// The moving occluder (docs/camera.md#the-moving-occluder).
std::vector<KeyRow> OccluderKeys() {
  const Limits positive = Limits::Positive();
  const Limits non_negative = Limits::NonNegative();
  return {
      PVSIM_SPEC_KEY(occluder.share, Real(Limits::Closed(0.0, 0.95)),
                     "share of the desired view a plate sliding in between camera and target "
                     "covers once in; 0: none"),
      PVSIM_SPEC_KEY(occluder.height_m, Real(positive),
                     "height of the occluder's face above the target (m), below target.depth"),
      PVSIM_SPEC_KEY(occluder.enter_s, Real(non_negative),
                     "episode time when the occluder starts sliding in (s)"),
      PVSIM_SPEC_KEY(occluder.slide_s, Real(positive), "time a slide in or out takes (s)"),
      PVSIM_SPEC_KEY(occluder.leave_s, Real(non_negative),
                     "episode time when it starts sliding out (s); 0: it stays"),
      PVSIM_SPEC_KEY(occluder.gray, Real(Limits::Closed(0.0, 1.0)),
                     "the occluder's colour (r = g = b, 0-1), lit as the scene is"),
  };
}

// The visual features (docs/method.md#features).
std::vector<KeyRow> FeatureKeys() {
  const Limits positive = Limits::Positive();
  return {
      PVSIM_SPEC_KEY(features.type, Enum<FeatureType>(),
                     "pvs: luminance; lwt: lifting-wavelet coefficients"),
      PVSIM_SPEC_KEY(features.border, Int(0, 2048), "pixels cropped on each side of the image"),
      PVSIM_SPEC_KEY(features.gradient, Enum<vision::GradientFilter>(), "image derivative filter"),
      PVSIM_SPEC_KEY(features.depth, Enum<vision::DepthMode>(),
                     "Z in the interaction matrix: constant Z*, rendered depth, or a plane estimated from the image motion"),
      PVSIM_SPEC_KEY(features.interaction, Enum<vision::InteractionMode>(),
                     "image the interaction matrix is computed on: I*, I or both"),
      PVSIM_SPEC_KEY(features.levels, Int(1, 5), "J, levels of the lifting transform (lwt)"),
      PVSIM_SPEC_KEY(features.filter, Enum<vision::LiftingFilter>(), "lifting filter (lwt)"),
      PVSIM_SPEC_KEY(features.subbands, Subbands(),
                     "subbands used as features (lwt); default: all of features.levels"),
      PVSIM_SPEC_KEY(features.weights, Numbers(positive),
                     "weight per subband, as many as features.subbands; default: all 1"),
      PVSIM_SPEC_KEY(features.normalize, Bool(),
                     "z-score each subband (cancels light gain/offset)"),
      PVSIM_SPEC_KEY(
          features.illumination, Enum<IlluminationModel>(),
          "gain field I = g*I* divided out of I at the sharp stage (one gain at the blurred "
          "ones): none, gain, planar, quadratic, cubic, quartic, quintic (polynomial degree 0-5)"),
      PVSIM_SPEC_KEY(features.robust, Enum<vision::RobustEstimator>(),
                     "M-estimator weighting of the error in H and g: none, or tukey (Tukey's "
                     "biweight, MAD scale)"),
      PVSIM_SPEC_KEY(features.robust_min_scale, Real(Limits::NonNegative()),
                     "least scale sigma of the robust weighting, in the features' units"),
      PVSIM_SPEC_KEY(features.robust_refits, Int(0, 20),
                     "times the robust weights are recomputed from the residual e - L x of the "
                     "weighted fit"),
  };
}

// The control law (docs/method.md#control-law) and the motion.
std::vector<KeyRow> ControlAndMotionKeys() {
  const Limits positive = Limits::Positive();
  const Limits non_negative = Limits::NonNegative();
  return {
      PVSIM_SPEC_KEY(control.law, Enum<ControlLawKind>(),
                     "lm: Levenberg-Marquardt; gn: Gauss-Newton (mu = 0)"),
      PVSIM_SPEC_KEY(control.gains, Enum<GainScheduleKind>(),
                     "fixed: control.lambda/mu; visp: ViSP's schedule; thesis: the thesis's rule of "
                     "|e|; adaptive: mu = control.mu until the cost stalls, then 1e-4"),
      PVSIM_SPEC_KEY(control.lambda, Real(positive), "gain lambda (1/s) of fixed gains"),
      PVSIM_SPEC_KEY(control.mu, Real(non_negative), "LM damping mu of fixed gains"),
      PVSIM_SPEC_KEY(control.period, Real(positive), "time between control updates/renders (s)"),
      PVSIM_SPEC_KEY(control.max_linear_speed, Real(positive), "saturation of |v| (m/s)"),
      PVSIM_SPEC_KEY(control.max_angular_speed_deg, Real(positive), "saturation of |w| (deg/s)"),
      PVSIM_SPEC_KEY(control.chatter_damping, Bool(),
                     "halve lambda while the twist reverses from one update to the next"),
      PVSIM_SPEC_KEY(control.latency_compensation, Bool(),
                     "a late frame's correction is moved by the camera's motion since its capture "
                     "(a Smith predictor; the noise filter's estimate is not)"),
      PVSIM_SPEC_KEY_AT("control.noise_filter", noise_filter, Enum<NoiseFilterMode>(),
                        "the sharp stage's law acts on its pose-error estimate filtered over frames: "
                        "auto (when the camera adds shot or read noise), on, off"),
      PVSIM_SPEC_KEY(motion.mode, Enum<MotionMode>(),
                     "camera: free-flying; kinematic: q += qdot*dt; dynamic: MuJoCo physics"),
      PVSIM_SPEC_KEY(motion.timestep, Real(Limits::AboveAtMost(0.0, 0.002)),
                     "physics timestep (s) in dynamic mode; control.period is a whole multiple "
                     "of it, at most 10000"),
      PVSIM_SPEC_KEY_AT("motion.servo", motion.joint_servo.mode, Enum<ServoMode>(),
                        "actuators track the integrated joint reference or the joint velocity"),
      PVSIM_SPEC_KEY_AT("motion.gravity_compensation", motion.joint_servo.gravity_compensation,
                        Bool(), "compensate gravity in the actuators"),
      PVSIM_SPEC_KEY_AT("motion.inertia_feedforward", motion.joint_servo.inertia_feedforward,
                        Bool(), "add M(q) times the change of commanded joint speed per step"),
      PVSIM_SPEC_KEY_AT("motion.dls_damping", motion.mapping.max_damping, Real(non_negative),
                        "rho of qdot = J^T (J J^T + rho^2 I)^-1 v_w"),
      PVSIM_SPEC_KEY_AT("motion.manipulability_threshold", motion.mapping.manipulability_threshold,
                        Real(positive), "sqrt(det(J J^T)) below which rho is raised"),
      PVSIM_SPEC_KEY_AT("motion.clearance", motion.mapping.clearance, Real(non_negative),
                        "m: a 6-joint arm's link nearer than this to a static geom is pushed off "
                        "it in the null space of the error norm (0: off)"),
      PVSIM_SPEC_KEY_AT("motion.clearance_gain", motion.mapping.clearance_gain,
                        Real(non_negative), "1/s: speed of that push per metre inside clearance"),
  };
}

// The lighting (docs/method.md#lighting).
std::vector<KeyRow> LightingKeys() {
  const Limits non_negative = Limits::NonNegative();
  return {
      PVSIM_SPEC_KEY(lighting.preset, Enum<LightingPreset>(), "named lighting scenario"),
      PVSIM_SPEC_KEY(lighting.changes, LightChanges(),
                     "timed light changes on top of the preset (step: value; ramp: end, from, "
                     "to; sine: amplitude, period, end)"),
      PVSIM_SPEC_KEY(lighting.randomize.seed_offset, Int64(0, kMaxInt64),
                     "randomised lighting draws use seed + seed_offset"),
      PVSIM_SPEC_KEY(lighting.randomize.diffuse, RangeOf(non_negative),
                     "gain range on every light's diffuse colour"),
      PVSIM_SPEC_KEY(lighting.randomize.ambient, RangeOf(non_negative), "gain range on ambient"),
      PVSIM_SPEC_KEY(lighting.randomize.specular, RangeOf(non_negative), "gain range on specular"),
      PVSIM_SPEC_KEY(lighting.randomize.pos, RangeOf(Limits::Any()),
                     "offset range per axis of every light's position (m)"),
      PVSIM_SPEC_KEY(lighting.randomize.dir_deg, RangeOf(Limits::Closed(0.0, 90.0)),
                     "tilt range of every light's direction (deg)"),
      PVSIM_SPEC_KEY(lighting.randomize.attenuation, RangeOf(non_negative),
                     "gain range on attenuation"),
      PVSIM_SPEC_KEY(lighting.randomize.cutoff_deg, RangeOf(Limits::Any()),
                     "offset range of spot cutoffs (deg)"),
      PVSIM_SPEC_KEY(lighting.randomize.exponent, RangeOf(non_negative),
                     "gain range on spot exponents"),
  };
}

// The scale space and the stop rules.
std::vector<KeyRow> ScheduleAndStopKeys() {
  const Limits non_negative = Limits::NonNegative();
  return {
      PVSIM_SPEC_KEY(schedule.blur_sigma_px, BlurSchedule(),
                     "Gaussian blur (px) of I and I* per stage, coarse to fine, ending at 0; "
                     "[0]: no scale space"),
      PVSIM_SPEC_KEY(schedule.switch_step_mm, Real(non_negative),
                     "a stage ends when the commanded step is below this (mm) and switch_step_deg"),
      PVSIM_SPEC_KEY(schedule.switch_step_deg, Real(non_negative),
                     "the rotation part of that bound (deg)"),
      PVSIM_SPEC_KEY(schedule.switch_patience, Int(1, kMaxIterationCount),
                     "a stage ends after this many updates without its cost falling 0.1 %"),
      PVSIM_SPEC_KEY(schedule.stage_max_iterations, Int(1, kMaxIterationCount),
                     "updates at most in every stage but the last"),
      PVSIM_SPEC_KEY(schedule.block_per_sigma, Real(Limits::Closed(0.0, 4.0)),
                     "a blurred stage samples blocks of this times its sigma (px); 0: every pixel"),
      PVSIM_SPEC_KEY(schedule.surround_ratio, Real(Limits::Closed(0.0, 8.0)),
                     "with features.illumination on, a blurred stage subtracts a blur of this "
                     "times its sigma (a difference of Gaussians); 0: none, else above 1"),
      PVSIM_SPEC_KEY(schedule.late_gains_when_sharp, Bool(),
                     "with control.gains visp, the sharp stage after coarse ones starts in its late "
                     "phase"),
      PVSIM_SPEC_KEY(schedule.normalize_contrast, Bool(),
                     "a blurred stage's features centred and scaled to unit RMS (zero-mean "
                     "normalised cost), with the interaction matrix of that map"),
      PVSIM_SPEC_KEY(schedule.registration, Bool(),
                     "before the stages, a global registration of I with I* and a pose-based "
                     "move to the registered pose, then the stages from sigma <= 4 px (false: "
                     "the stages alone, from the first)"),
      PVSIM_SPEC_KEY(stop.max_iterations, Int(1, kMaxIterationCount), "control iterations at most"),
      PVSIM_SPEC_KEY(stop.error_threshold, Real(non_negative),
                     "converged when the RMS gray level of e is at or below this (0: never)"),
      PVSIM_SPEC_KEY(stop.min_step_mm, Real(non_negative),
                     "camera motion per iteration (mm) below which the step counts as still"),
      PVSIM_SPEC_KEY(stop.min_step_deg, Real(non_negative),
                     "camera rotation per iteration (deg) below which the step counts as still"),
      PVSIM_SPEC_KEY(stop.stagnation_window, Int(1, kMaxIterationCount),
                     "iterations of still steps that end the episode"),
      PVSIM_SPEC_KEY(stop.stall_window, Int(1, kMaxIterationCount),
                     "stalled after this many iterations of a phase without a 0.5 % better error"),
      PVSIM_SPEC_KEY(stop.joint_limit_window, Int(1, kMaxIterationCount),
                     "joint_limit after this many iterations with a joint blocked at a position "
                     "limit"),
      PVSIM_SPEC_KEY(stop.min_similarity, Real(Limits::Closed(-1.0, 1.0)),
                     "still steps end the episode as converged only if s and s* correlate at "
                     "least this well (zero-mean normalised cross-correlation)"),
      PVSIM_SPEC_KEY(stop.settle_correction_mm, Real(non_negative),
                     "still steps end the episode only if the Gauss-Newton correction H^-1 L^T e "
                     "is below this (mm) and settle_correction_deg"),
      PVSIM_SPEC_KEY(stop.settle_correction_deg, Real(non_negative),
                     "the rotation part of that bound (deg)"),
      PVSIM_SPEC_KEY(stop.divergence_factor, Real({1.0, Limits().hi, true, false}),
                     "diverged when |e| exceeds this multiple of its initial value"),
      PVSIM_SPEC_KEY(stop.min_coverage, Real(Limits::AboveAtMost(0.0, 1.0)),
                     "target_lost when less of the image than this fraction shows the target"),
  };
}

// The pass criteria, the video and the sweep.
std::vector<KeyRow> OutputAndSweepKeys() {
  const Limits positive = Limits::Positive();
  const Limits non_negative = Limits::NonNegative();
  return {
      PVSIM_SPEC_KEY(pass.translation_mm, Real(positive),
                     "pass: final translation error per axis at most this (mm)"),
      PVSIM_SPEC_KEY(pass.rotation_deg, Real(positive),
                     "pass: final rotation error per axis at most this (deg)"),
      PVSIM_SPEC_KEY(video.width, EvenInt(64, 7680),
                     "width of the composed video frame (px); its height, from the camera's "
                     "aspect ratio, at most 7680"),
      PVSIM_SPEC_KEY(video.fps, Int(1, 240), "video frame rate (1/s)"),
      PVSIM_SPEC_KEY(video.every, Int(1, 100000), "control iterations per video frame"),
      PVSIM_SPEC_KEY(sweep.translation_mm, RangeOf(non_negative),
                     "range of the norm of random start translations (mm)"),
      PVSIM_SPEC_KEY(sweep.rotation_deg, RangeOf(Limits::Closed(0.0, 180.0)),
                     "range of the norm of random start rotations (deg)"),
      PVSIM_SPEC_KEY(sweep.levels, Int(1, 100),
                     "difficulty bins splitting both ranges evenly; trials cycle through them"),
      PVSIM_SPEC_KEY(sweep.random_lighting, Bool(), "draw lighting.randomize for every trial"),
      PVSIM_SPEC_KEY(sweep.controllers, Controllers(),
                     "controllers run on the same draws: {name, set: {dotted.key: value}}"),
  };
}

std::vector<KeyRow> BuildTable() {
  std::vector<KeyRow> rows;
  for (std::vector<KeyRow> (*section)() :
       {SceneKeys, CameraModelKeys, TargetAndStartKeys, OccluderKeys, FeatureKeys,
        ControlAndMotionKeys, LightingKeys, ScheduleAndStopKeys, OutputAndSweepKeys}) {
    for (KeyRow& row : section()) rows.push_back(std::move(row));
  }
  // The resolved writer opens each section once, so a section's keys must be contiguous.
  std::set<std::string> closed;
  std::string previous_section;
  for (const KeyRow& row : rows) {
    const std::size_t dot = row.name.rfind('.');
    const std::string section = dot == std::string::npos ? "" : row.name.substr(0, dot);
    if (section != previous_section) {
      PVSIM_THROW_UNLESS(closed.count(section) == 0, row.name, "section split in the key table");
      closed.insert(previous_section);
      previous_section = section;
    }
  }
  return rows;
}

#undef PVSIM_SPEC_KEY
#undef PVSIM_SPEC_KEY_AT

const std::set<std::string>& Sections() {
  static const std::set<std::string> sections = [] {
    std::set<std::string> result;
    for (const KeyRow& row : KeyTable()) {
      for (std::size_t dot = row.name.find('.'); dot != std::string::npos;
           dot = row.name.find('.', dot + 1)) {
        result.insert(row.name.substr(0, dot));
      }
    }
    return result;
  }();
  return sections;
}

std::string LastComponent(const std::string& name) {
  const std::size_t dot = name.rfind('.');
  return dot == std::string::npos ? name : name.substr(dot + 1);
}

// The first leaf path under an unknown key, so that "contol: {lambda: 3}" reports contol.lambda.
std::string FirstLeaf(const YAML::Node& node, const std::string& path) {
  if (node.IsMap() && node.size() > 0) {
    const auto first = node.begin();
    if (first->first.IsScalar())
      return FirstLeaf(first->second, path + "." + first->first.Scalar());
  }
  return path;
}

std::string NodeKind(const YAML::Node& node) {
  if (node.IsSequence()) return "a list";
  if (node.IsScalar()) return Echo(node);
  return "nothing";
}

// The controller at `item` of sweep.controllers; `earlier` are the ones before it (names unique).
SweepController DecodeController(const YAML::Node& entry, const ReadContext& item,
                                 const std::vector<SweepController>& earlier) {
  if (!entry.IsMap()) item.Fail("expected a map {name, set}, got " + Echo(entry));
  std::optional<YAML::Node> name_node;
  std::optional<YAML::Node> set_node;
  for (const auto& member : entry) {
    const std::string key = member.first.IsScalar() ? member.first.Scalar() : Echo(member.first);
    std::optional<YAML::Node>* slot = key == "name"  ? &name_node
                                      : key == "set" ? &set_node
                                                     : nullptr;
    if (slot == nullptr) {
      const auto suggestion = Suggest(key, {"name", "set"});
      item.Child("." + key).Fail(
          "unknown key" + (suggestion ? " (did you mean " + *suggestion + "?)" : std::string()) +
          "; a controller takes name and set");
    }
    if (slot->has_value()) item.Child("." + key).Fail("duplicate key");
    slot->emplace(member.second);
  }
  SweepController controller;
  if (!name_node) item.Child(".name").Fail("missing (every controller needs a name)");
  controller.name = Name().decode(*name_node, item.Child(".name"));
  for (const SweepController& other : earlier) {
    if (other.name == controller.name) {
      item.Child(".name").Fail("duplicate controller name \"" + controller.name + "\"");
    }
  }
  if (set_node && !set_node->IsNull()) {
    const ReadContext set_context = item.Child(".set");
    if (!set_node->IsMap()) {
      set_context.Fail("expected a map {dotted.key: value, ...}, got " + Echo(*set_node));
    }
    std::vector<FlatEntry> entries;
    Flatten(*set_node, "", set_context.Child("."), entries);
    for (const FlatEntry& flat : entries) {
      if (flat.key.rfind("sweep.", 0) == 0) {
        set_context.Child("." + flat.key).Fail("cannot be set per controller");
      }
      YAML::Emitter out;
      out.SetSeqFormat(YAML::Flow);
      out.SetMapFormat(YAML::Flow);
      out << flat.value;
      controller.set[flat.key] = out.c_str();
    }
  }
  return controller;
}

void EmitControllers(YAML::Emitter& out, const std::vector<SweepController>& value) {
  if (value.empty()) {
    out << YAML::Flow << YAML::BeginSeq << YAML::EndSeq;
    return;
  }
  out << YAML::Block << YAML::BeginSeq;
  for (const SweepController& controller : value) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << YAML::DoubleQuoted << controller.name;
    out << YAML::Key << "set" << YAML::Value;
    if (controller.set.empty()) {
      out << YAML::Flow << YAML::BeginMap << YAML::EndMap;
    } else {
      out << YAML::BeginMap;
      for (const auto& [key, text] : controller.set) {
        out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::Load(text);
      }
      out << YAML::EndMap;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

Codec<std::vector<SweepController>> Controllers() {
  Codec<std::vector<SweepController>> codec;
  codec.type = "list of {name, set: {dotted.key: value}}";
  codec.decode = [](const YAML::Node& node, const ReadContext& context) {
    std::vector<SweepController> controllers;
    if (node.IsNull()) return controllers;
    if (!node.IsSequence()) {
      context.Fail("expected a list of controllers {name, set}, got " + Echo(node));
    }
    for (std::size_t i = 0; i < node.size(); ++i) {
      controllers.push_back(
          DecodeController(node[i], context.Child("[" + std::to_string(i) + "]"), controllers));
    }
    return controllers;
  };
  codec.emit = EmitControllers;
  return codec;
}

}  // namespace

const std::vector<KeyRow>& KeyTable() {
  static const std::vector<KeyRow> table = BuildTable();
  return table;
}

const KeyRow* FindKey(const std::string& name) {
  const std::vector<KeyRow>& table = KeyTable();
  const auto found =
      std::find_if(table.begin(), table.end(), [&](const KeyRow& row) { return row.name == name; });
  return found == table.end() ? nullptr : &*found;
}

bool IsSection(const std::string& name) { return Sections().count(name) > 0; }

std::string SuggestKey(const std::string& name) {
  std::vector<std::string> candidates(Sections().begin(), Sections().end());
  std::transform(KeyTable().begin(), KeyTable().end(), std::back_inserter(candidates),
                 [](const KeyRow& row) { return row.name; });
  const auto closest = Suggest(name, candidates);
  // A one-letter slip first, then a known key name in the wrong section ("lambda", "camera.depth"),
  // then any close spelling.
  if (closest && EditDistance(name, *closest) <= 1) return " (did you mean " + *closest + "?)";
  const std::string last = LastComponent(name);
  std::vector<std::string> same_name;
  for (const KeyRow& row : KeyTable()) {
    if (LastComponent(row.name) == last && row.name != name) same_name.push_back(row.name);
  }
  if (!same_name.empty()) {
    std::string text = " (did you mean ";
    for (std::size_t i = 0; i < same_name.size(); ++i) {
      text += (i == 0 ? "" : i + 1 == same_name.size() ? " or " : ", ") + same_name[i];
    }
    return text + "?)";
  }
  return closest ? " (did you mean " + *closest + "?)" : "";
}

void Flatten(const YAML::Node& node, const std::string& path, const ReadContext& context,
             std::vector<FlatEntry>& entries) {
  const ReadContext here = context.Child(path);
  if (FindKey(path) != nullptr) {
    const int line = node.Mark().line >= 0 ? node.Mark().line + 1 : 0;
    for (const FlatEntry& entry : entries) {
      if (entry.key == path) {
        here.Fail(entry.line > 0 && line > 0
                      ? "duplicate key (lines " + std::to_string(entry.line) + " and " +
                            std::to_string(line) + ")"
                      : std::string("duplicate key"));
      }
    }
    entries.push_back({path, node, line});
    return;
  }
  if (path.empty() || IsSection(path)) {
    if (node.IsNull()) return;
    if (!node.IsMap()) {
      if (path.empty()) {
        context.Fail("expected a map of keys (seed, scene, camera, ...), got " + NodeKind(node));
      }
      here.Fail("expected a map of " + path + ".* keys, got " + Echo(node));
    }
    std::set<std::string> seen;
    for (const auto& entry : node) {
      if (!entry.first.IsScalar()) {
        context.Child(path).Fail("keys must be names, got " + Echo(entry.first));
      }
      const std::string key = entry.first.Scalar();
      if (key.empty()) here.Fail("empty key");
      const std::string full = path.empty() ? key : path + "." + key;
      if (!seen.insert(key).second && FindKey(full) == nullptr) {
        const int line = entry.first.Mark().line + 1;
        context.Child(full).Fail("duplicate key (line " + std::to_string(line) + ")");
      }
      Flatten(entry.second, full, context, entries);
    }
    return;
  }
  const std::string leaf = FirstLeaf(node, path);
  context.Child(leaf).Fail("unknown key" + SuggestKey(leaf));
}

std::string EmitValueText(const KeyRow& row, const EpisodeSpec& spec) {
  YAML::Emitter out;
  out.SetSeqFormat(YAML::Flow);
  out.SetMapFormat(YAML::Flow);
  row.emit(out, spec);
  return out.c_str();
}

}  // namespace internal
}  // namespace spec
}  // namespace pvsim
