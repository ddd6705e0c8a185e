// Lighting tests on the real scene and renderer at the desired pose: every schedulable field
// changes the image as predicted and only from its start time, validation messages, seeded
// randomisation, presets.
#include "world/lighting.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "core/errors.h"
#include "render/renderer.h"
#include "support/allocation_guard.h"
#include "support/scene.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"

PVSIM_INSTALL_ALLOCATION_COUNTER();

namespace pvsim::world {
namespace {

using ::testing::HasSubstr;

constexpr double kDuration = 10.0;  // s, the episode length given to presets
const std::string kSpec = "test.yaml";

// The scene at the desired pose with one texture, a renderer and its image buffers.
struct Scene {
  explicit Scene(const WorldOptions& options)
      : world(options),
        state(world),
        renderer(world.model()),
        images(world.intrinsics().width, world.intrinsics().height) {
    const IkResult result = SolveCameraPose(
        world, state, DesiredCameraPose(state.TargetPose(world), testing::kThesisDepth),
        world.home());
    PVSIM_THROW_UNLESS(result.converged, result.problem);
  }

  GrayImage Render(const mjModel* model) {
    renderer.Render(model, state.data(), world.camera_id(), {}, images);
    return images.gray;
  }

  // The image at episode time t under `options`; the scene is left at nominal lighting.
  GrayImage RenderAt(const LightingOptions& options, double t) {
    EpisodeLighting lighting(world, options, kDuration, 7, kSpec);
    lighting.Update(t, state.data());
    GrayImage gray = Render(lighting.model());
    lighting.SetNominal(state.data());
    return gray;
  }

  // Pixel (u, v) of a world point.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_w) const {
    const Eigen::Vector3d p_c = state.CameraPose(world).inverse() * p_w;
    const Intrinsics& k = world.intrinsics();
    return {k.fx * p_c.x() / p_c.z() + k.cx, k.fy * p_c.y() / p_c.z() + k.cy};
  }

  // Where the ray from `origin` along `dir` meets the target's plane.
  Eigen::Vector3d HitTarget(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
    const Eigen::Isometry3d w_T_o = state.TargetPose(world);
    const Eigen::Vector3d n = w_T_o.linear().col(2);
    const double s = n.dot(w_T_o.translation() - origin) / n.dot(dir);
    return origin + s * dir;
  }

  World world;
  WorldState state;
  render::Renderer renderer;
  render::RenderedImages images;
};

// A white target: the rendered gray is 255 × the (clamped) light that reaches it.
std::string WhiteTexture() {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("pvsim_lighting_white_" + std::to_string(::getpid()) + ".png"))
                               .string();
  cv::imwrite(path, cv::Mat(86, 120, CV_8UC3, cv::Scalar(255, 255, 255)));
  return path;
}

Scene& Textured() {
  static Scene* scene = new Scene(testing::ThesisWorldOptions());
  return *scene;
}

Scene& White() {
  static Scene* scene = [] {
    WorldOptions options = testing::ThesisWorldOptions();
    options.target.texture = WhiteTexture();
    Scene* scene = new Scene(options);
    std::filesystem::remove(options.target.texture);  // the model holds the texture now
    return scene;
  }();
  return *scene;
}

LightChange Step(const std::string& light, LightField field, std::vector<double> value,
                 double start = 0.0) {
  LightChange change;
  change.light = light;
  change.field = field;
  change.kind = ChangeKind::kStep;
  change.start = start;
  change.value = std::move(value);
  return change;
}

LightChange Ramp(const std::string& light, LightField field, double start, double end,
                 std::vector<double> from, std::vector<double> to) {
  LightChange change = Step(light, field, {}, start);
  change.kind = ChangeKind::kRamp;
  change.end = end;
  change.from = std::move(from);
  change.to = std::move(to);
  return change;
}

LightChange Sine(const std::string& light, LightField field, double start, double end,
                 std::vector<double> amplitude, double period) {
  LightChange change = Step(light, field, {}, start);
  change.kind = ChangeKind::kSine;
  change.end = end;
  change.amplitude = std::move(amplitude);
  change.period = period;
  return change;
}

LightingOptions With(std::vector<LightChange> changes) {
  LightingOptions options;
  options.changes = std::move(changes);
  return options;
}

std::string ErrorOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no InputError)";
}

// The light a directional-only model puts on the upward-facing target (per channel r), clamped at 1
// as MuJoCo's fixed-function lighting does; the headlight shines along the camera's axis, straight
// down.
double DirectionalLight(const mjModel* m) {
  double light = 0.0;
  for (int i = 0; i < m->nlight; ++i) {
    if (!m->light_active[i]) continue;
    EXPECT_TRUE(m->light_directional[i] ||
                (m->light_diffuse[3 * i] == 0 && m->light_ambient[3 * i] == 0))
        << "light " << i << " is a lit spot; this prediction covers directional lights only";
    const Eigen::Vector3d dir =
        Eigen::Map<const Eigen::Vector3d>(m->light_dir + 3 * i).normalized();
    light += m->light_ambient[3 * i] + m->light_diffuse[3 * i] * std::max(0.0, -dir.z());
  }
  if (m->vis.headlight.active) light += m->vis.headlight.ambient[0] + m->vis.headlight.diffuse[0];
  return std::min(light, 1.0);
}

// The image ratio the directional prediction expects between `options` at t and nominal lighting.
double PredictedRatio(const LightingOptions& options, double t) {
  Scene& scene = Textured();
  EpisodeLighting lighting(scene.world, options, kDuration, 7, kSpec);
  lighting.Update(t, nullptr);
  return DirectionalLight(lighting.model()) / DirectionalLight(scene.world.model());
}

struct Region {
  int count = 0;
  double u = 0.0;
  double v = 0.0;
};

// Pixels where `mask` holds, and their centroid.
Region RegionOf(const Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic>& mask) {
  Region region;
  for (int v = 0; v < mask.rows(); ++v) {
    for (int u = 0; u < mask.cols(); ++u) {
      if (!mask(v, u)) continue;
      ++region.count;
      region.u += u;
      region.v += v;
    }
  }
  if (region.count > 0) {
    region.u /= region.count;
    region.v /= region.count;
  }
  return region;
}

// Relative brightening of `image` over `base`, pixel by pixel (the texture cancels).
Eigen::ArrayXXd Gain(const GrayImage& image, const GrayImage& base) {
  return image.array() / base.array().max(1.0) - 1.0;
}

// Pixels brightened by more than half the largest relative brightening.
Region BrightRegion(const GrayImage& image, const GrayImage& base) {
  const Eigen::ArrayXXd gain = Gain(image, base);
  return RegionOf(gain > 0.5 * gain.maxCoeff());
}

// ---- Schedule evaluation (no rendering) ----

class LightScheduleTest : public ::testing::Test {
 protected:
  LightScheduleTest()
      : model_(Textured().world.model()), base_(LightValues::Read(model_)), out_(base_) {
    key_ = mj_name2id(model_, mjOBJ_LIGHT, "key");
    spot_ = mj_name2id(model_, mjOBJ_LIGHT, "spot");
  }

  const LightValues& At(double t) {
    schedule_.Evaluate(t, base_, out_);
    return out_;
  }

  const mjModel* model_;
  LightValues base_;
  LightValues out_;
  LightSchedule schedule_;
  int key_ = -1;
  int spot_ = -1;
};

TEST_F(LightScheduleTest, StepHoldsItsValueFromItsStartOn) {
  schedule_.Append(model_, {Step("key", LightField::kDiffuse, {0.2, 0.3, 0.4}, 2.0)}, kSpec);
  EXPECT_EQ(At(1.999).lights[key_].diffuse, base_.lights[key_].diffuse);
  EXPECT_EQ(At(2.0).lights[key_].diffuse, (std::array<double, 3>{0.2, 0.3, 0.4}));
  EXPECT_EQ(At(100.0).lights[key_].diffuse, (std::array<double, 3>{0.2, 0.3, 0.4}));
}

TEST_F(LightScheduleTest, RampInterpolatesAndHoldsItsEndValue) {
  schedule_.Append(model_, {Ramp("spot", LightField::kCutoff, 1.0, 3.0, {10.0}, {30.0})}, kSpec);
  EXPECT_DOUBLE_EQ(At(0.5).lights[spot_].cutoff, base_.lights[spot_].cutoff);
  EXPECT_DOUBLE_EQ(At(1.0).lights[spot_].cutoff, 10.0);
  EXPECT_DOUBLE_EQ(At(1.5).lights[spot_].cutoff, 15.0);
  EXPECT_DOUBLE_EQ(At(3.0).lights[spot_].cutoff, 30.0);
  EXPECT_DOUBLE_EQ(At(50.0).lights[spot_].cutoff, 30.0);
}

TEST_F(LightScheduleTest, SineOscillatesAroundThePreviousValueAndStops) {
  schedule_.Append(model_, {Sine("spot", LightField::kPos, 1.0, 2.0, {0.1, 0.0, -0.2}, 0.4)},
                   kSpec);
  const std::array<double, 3> p0 = base_.lights[spot_].pos;
  EXPECT_EQ(At(0.9).lights[spot_].pos, p0);
  const std::array<double, 3> quarter = At(1.1).lights[spot_].pos;  // sin(π/2) = 1
  EXPECT_NEAR(quarter[0], p0[0] + 0.1, 1e-12);
  EXPECT_NEAR(quarter[1], p0[1], 1e-12);
  EXPECT_NEAR(quarter[2], p0[2] - 0.2, 1e-12);
  const std::array<double, 3> three_quarters = At(1.3).lights[spot_].pos;
  EXPECT_NEAR(three_quarters[0], p0[0] - 0.1, 1e-12);
  EXPECT_EQ(At(2.01).lights[spot_].pos, p0);
}

TEST_F(LightScheduleTest, LaterChangesApplyOnTopOfEarlierOnes) {
  LightChange gain = Ramp("key", LightField::kDiffuse, 0.0, 4.0, {1.0, 1.0, 1.0}, {2.0, 2.0, 2.0});
  gain.gain = true;
  LightChange flicker = Sine("key", LightField::kDiffuse, 0.0, 100.0, {0.5, 0.5, 0.5}, 4.0);
  flicker.gain = true;
  schedule_.Append(model_, {Step("key", LightField::kDiffuse, {0.4, 0.4, 0.4}, 1.0), gain, flicker},
                   kSpec);
  // t = 0: gain 1, sin 0, the step not yet: authored.
  EXPECT_NEAR(At(0.0).lights[key_].diffuse[0], base_.lights[key_].diffuse[0], 1e-12);
  // t = 1: 0.4 · 1.25 · (1 + 0.5 · sin(π/2)).
  EXPECT_NEAR(At(1.0).lights[key_].diffuse[0], 0.4 * 1.25 * 1.5, 1e-12);
  // t = 3: 0.4 · 1.75 · (1 + 0.5 · sin(3π/2)).
  EXPECT_NEAR(At(3.0).lights[key_].diffuse[0], 0.4 * 1.75 * 0.5, 1e-12);
}

TEST_F(LightScheduleTest, ValuesStayWhereMuJoCoAcceptsThem) {
  schedule_.Append(model_,
                   {Sine("key", LightField::kAmbient, 0.0, 10.0, {1.0, 1.0, 1.0}, 4.0),
                    Sine("spot", LightField::kCutoff, 0.0, 10.0, {500.0}, 4.0)},
                   kSpec);
  EXPECT_EQ(At(3.0).lights[key_].ambient, (std::array<double, 3>{0.0, 0.0, 0.0}));  // not negative
  EXPECT_DOUBLE_EQ(At(1.0).lights[spot_].cutoff, 180.0);
  EXPECT_DOUBLE_EQ(At(3.0).lights[spot_].cutoff, 0.0);
}

TEST_F(LightScheduleTest, HeadlightAndMocapBodiesAreScheduled) {
  schedule_.Append(
      model_,
      {Step(kHeadlightName, LightField::kActive, {1.0}, 1.0),
       Ramp(kHeadlightName, LightField::kSpecular, 0.0, 2.0, {0, 0, 0}, {0.2, 0.4, 0.6}),
       Ramp(kOccluderName, LightField::kPos, 0.0, 2.0, {0, 0, 0}, {1.0, 2.0, 3.0})},
      kSpec);
  EXPECT_TRUE(schedule_.moves_geometry());
  EXPECT_EQ(At(0.5).headlight.active, 0.0);
  EXPECT_EQ(At(1.0).headlight.active, 1.0);
  EXPECT_NEAR(At(1.0).headlight.specular[2], 0.3, 1e-12);
  EXPECT_NEAR(At(1.0).mocap_pos[0][1], 1.0, 1e-12);
}

TEST_F(LightScheduleTest, EvaluateDoesNotAllocate) {
  schedule_.Append(
      model_, PresetChanges(Textured().world, LightingPreset::kThesisVariation, kDuration, kSpec),
      kSpec, "lighting.preset");
  At(0.5);
  testing::AllocationGuard guard;
  for (double t = 0.0; t < 10.0; t += 0.04) At(t);
  EXPECT_EQ(guard.allocations(), 0);
}

// ---- Validation ----

class LightScheduleValidationTest : public ::testing::Test {
 protected:
  std::string Error(const LightChange& change) {
    // The bad change is the second one, so its index shows in the field name.
    const std::vector<LightChange> changes = {Step("key", LightField::kActive, {1.0}), change};
    return ErrorOf([&] { LightSchedule().Append(Textured().world.model(), changes, kSpec); });
  }
};

TEST_F(LightScheduleValidationTest, UnknownLightListsLightsAndMocapBodies) {
  EXPECT_EQ(
      Error(Step("sun", LightField::kDiffuse, {1, 1, 1})),
      "test.yaml: lighting.changes[1].light: no light 'sun' (lights: key, fill, spot, headlight; "
      "mocap bodies: occluder)");
}

TEST_F(LightScheduleValidationTest, FieldsTheTargetLacks) {
  EXPECT_EQ(
      Error(Step(kHeadlightName, LightField::kPos, {0, 0, 1})),
      "test.yaml: lighting.changes[1].field: the headlight has no pos (it takes ambient, diffuse, "
      "specular, active)");
  EXPECT_EQ(
      Error(Step(kOccluderName, LightField::kDiffuse, {1, 1, 1})),
      "test.yaml: lighting.changes[1].field: 'occluder' is a mocap body, which takes pos only, got "
      "diffuse");
}

TEST_F(LightScheduleValidationTest, WrongValueCounts) {
  EXPECT_EQ(Error(Step("key", LightField::kDiffuse, {0.5, 0.5})),
            "test.yaml: lighting.changes[1].value: expected 3 numbers for diffuse, got 2");
  EXPECT_EQ(Error(Ramp("spot", LightField::kCutoff, 0, 1, {10}, {10, 20})),
            "test.yaml: lighting.changes[1].to: expected 1 number for cutoff, got 2");
  EXPECT_EQ(Error(Sine("key", LightField::kDir, 0, 1, {}, 1)),
            "test.yaml: lighting.changes[1].amplitude: expected 3 numbers for dir, got 0");
}

TEST_F(LightScheduleValidationTest, ValuesOutOfRange) {
  EXPECT_EQ(Error(Step("key", LightField::kDiffuse, {0.5, -0.1, 0.5})),
            "test.yaml: lighting.changes[1].value: colours must be >= 0, got [0.5, -0.1, 0.5]");
  EXPECT_EQ(Error(Ramp(kHeadlightName, LightField::kAmbient, 0, 1, {-1, 0, 0}, {0, 0, 0})),
            "test.yaml: lighting.changes[1].from: colours must be >= 0, got [-1, 0, 0]");
  EXPECT_EQ(Error(Step("spot", LightField::kAttenuation, {1, -0.5, 0})),
            "test.yaml: lighting.changes[1].value: attenuation must be >= 0, got [1, -0.5, 0]");
  EXPECT_EQ(Error(Step("spot", LightField::kCutoff, {200})),
            "test.yaml: lighting.changes[1].value: cutoff must be in [0, 180] deg, got 200");
  EXPECT_EQ(
      Error(Step("spot", LightField::kExponent, {130})),
      "test.yaml: lighting.changes[1].value: exponent must be in [0, 128] (OpenGL's range), got "
      "130");
  EXPECT_EQ(Error(Step("spot", LightField::kActive, {0.5})),
            "test.yaml: lighting.changes[1].value: active must be 0 or 1, got 0.5");
  EXPECT_EQ(Error(Step("spot", LightField::kDir, {0, 0, 0})),
            "test.yaml: lighting.changes[1].value: a light direction must not be zero");
  EXPECT_EQ(Error(Step("key", LightField::kPos, {0, NAN, 0})),
            "test.yaml: lighting.changes[1].value: must be finite, got [0, nan, 0]");
}

TEST_F(LightScheduleValidationTest, TimesAndKinds) {
  EXPECT_EQ(
      Error(Ramp("key", LightField::kDiffuse, 2.0, 1.0, {0, 0, 0}, {1, 1, 1})),
      "test.yaml: lighting.changes[1].end: a ramp must end after it starts (start 2 s), got 1");
  EXPECT_EQ(
      Error(Ramp("key", LightField::kDiffuse, 1.0, INFINITY, {0, 0, 0}, {1, 1, 1})),
      "test.yaml: lighting.changes[1].end: a ramp must end after it starts (start 1 s), got inf");
  EXPECT_EQ(Error(Step("key", LightField::kDiffuse, {1, 1, 1}, -1.0)),
            "test.yaml: lighting.changes[1].start: must be a finite time >= 0 s, got -1");
  EXPECT_EQ(Error(Sine("key", LightField::kDiffuse, 0, 5, {0.1, 0.1, 0.1}, 0.0)),
            "test.yaml: lighting.changes[1].period: must be > 0 s, got 0");
  EXPECT_EQ(
      Error(Sine("key", LightField::kDiffuse, 3, 2, {0.1, 0.1, 0.1}, 1.0)),
      "test.yaml: lighting.changes[1].end: a sine must end after it starts (start 3 s), got 2");
  EXPECT_EQ(
      Error(Ramp("key", LightField::kCastShadow, 0, 1, {0}, {1})),
      "test.yaml: lighting.changes[1].kind: only step changes can switch castshadow, got ramp");
  LightChange gain = Step("key", LightField::kDir, {0, 0, -1});
  gain.gain = true;
  EXPECT_EQ(
      Error(gain),
      "test.yaml: lighting.changes[1].gain: a gain applies to colours, attenuation, cutoff and "
      "exponent, not to dir");
}

TEST_F(LightScheduleValidationTest, RandomisationRanges) {
  LightRandomization bad;
  bad.ambient = {1.2, 0.8};
  EXPECT_EQ(ErrorOf([&] { ValidateLightRandomization(bad, kSpec); }),
            "test.yaml: lighting.randomize.ambient: min must be <= max, got [1.2, 0.8]");
  bad = {};
  bad.diffuse = {-0.5, 1.0};
  EXPECT_EQ(ErrorOf([&] { ValidateLightRandomization(bad, kSpec); }),
            "test.yaml: lighting.randomize.diffuse: gains must be >= 0, got [-0.5, 1]");
  bad = {};
  bad.dir_deg = {0.0, 120.0};
  EXPECT_EQ(ErrorOf([&] { ValidateLightRandomization(bad, kSpec); }),
            "test.yaml: lighting.randomize.dir_deg: must lie in [0, 90], got [0, 120]");
}

TEST_F(LightScheduleValidationTest, EpisodeLightingReportsTheSpecsChanges) {
  LightingOptions options =
      With({Step("key", LightField::kActive, {0.0}), Step("spot", LightField::kExponent, {-2.0})});
  options.preset = LightingPreset::kThesisVariation;  // its own changes do not shift the index
  EXPECT_EQ(
      ErrorOf([&] { EpisodeLighting(Textured().world, options, kDuration, 1, kSpec); }),
      "test.yaml: lighting.changes[1].value: exponent must be in [0, 128] (OpenGL's range), got "
      "-2");
}

// ---- Rendered effect of each field ----

class LightingRenderTest : public ::testing::Test {
 protected:
  LightingRenderTest() : scene_(Textured()), nominal_(scene_.Render(scene_.world.model())) {}

  // Asserts that the image changes as the directional prediction says at `after`, and not at
  // `before`.
  void ExpectRatioFrom(const LightingOptions& options, double before, double after) {
    const GrayImage early = scene_.RenderAt(options, before);
    EXPECT_EQ((early - nominal_).cwiseAbs().maxCoeff(), 0.0) << "changed before its start";
    const double predicted = PredictedRatio(options, after);
    const double measured = scene_.RenderAt(options, after).mean() / nominal_.mean();
    EXPECT_GT(std::abs(predicted - 1.0), 0.05) << "the change should be measurable";
    EXPECT_NEAR(measured, predicted, 0.015) << "predicted " << predicted;
  }

  Scene& scene_;
  GrayImage nominal_;
};

TEST_F(LightingRenderTest, DiffuseUpBrightensFromItsStart) {
  ExpectRatioFrom(With({Step("key", LightField::kDiffuse, {0.65, 0.65, 0.65}, 1.0)}), 0.96, 1.0);
  EXPECT_GT(PredictedRatio(With({Step("key", LightField::kDiffuse, {0.65, 0.65, 0.65})}), 0), 1.1);
}

TEST_F(LightingRenderTest, AmbientUpBrightens) {
  ExpectRatioFrom(With({Ramp("fill", LightField::kAmbient, 2.0, 3.0, {0, 0, 0}, {0.2, 0.2, 0.2})}),
                  1.9, 3.5);
  EXPECT_GT(PredictedRatio(With({Step("fill", LightField::kAmbient, {0.2, 0.2, 0.2})}), 0), 1.2);
}

TEST_F(LightingRenderTest, ActiveZeroDarkens) {
  ExpectRatioFrom(With({Step("key", LightField::kActive, {0.0}, 0.5)}), 0.25, 0.5);
  EXPECT_LT(PredictedRatio(With({Step("key", LightField::kActive, {0.0})}), 0), 0.2);
}

TEST_F(LightingRenderTest, KeyDirectionTiltDarkensByItsCosine) {
  // 60° from the vertical: the target receives cos 60° of the key light.
  const double s = std::sin(M_PI / 3), c = std::cos(M_PI / 3);
  ExpectRatioFrom(With({Step("key", LightField::kDir, {0.0, -s, -c}, 4.0)}), 3.0, 4.0);
}

TEST_F(LightingRenderTest, HeadlightFields) {
  // The headlight shines along the camera's axis, straight onto the target.
  ExpectRatioFrom(With({Step(kHeadlightName, LightField::kActive, {1.0}, 1.0),
                        Step(kHeadlightName, LightField::kDiffuse, {0.2, 0.2, 0.2}, 0.0)}),
                  0.5, 1.0);
  ExpectRatioFrom(With({Step(kHeadlightName, LightField::kActive, {1.0}, 0.0),
                        Step(kHeadlightName, LightField::kAmbient, {0.15, 0.15, 0.15}, 2.0)}),
                  1.0, 2.0);
  // Colours without `active` leave the image alone.
  const GrayImage off =
      scene_.RenderAt(With({Step(kHeadlightName, LightField::kDiffuse, {0.5, 0.5, 0.5})}), 1.0);
  EXPECT_EQ((off - nominal_).cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(LightingRenderTest, SpecularBrightensASpecularTarget) {
  // The target is matte (material specular 0), so this test makes it glossy in its own model copy.
  for (const std::string& light : {std::string("key"), std::string(kHeadlightName)}) {
    LightingOptions options = With({Step(light, LightField::kSpecular, {0.3, 0.3, 0.3}, 1.0)});
    if (light == kHeadlightName) options.changes.push_back(Step(light, LightField::kActive, {1.0}));
    EpisodeLighting lighting(scene_.world, options, kDuration, 7, kSpec);
    const int material = mj_name2id(lighting.model(), mjOBJ_MATERIAL, "target");
    ASSERT_GE(material, 0);
    lighting.model()->mat_specular[material] = 1.0f;
    lighting.model()->mat_shininess[material] = 0.0f;
    lighting.Update(0.9, scene_.state.data());
    const GrayImage before = scene_.Render(lighting.model());
    lighting.Update(1.1, scene_.state.data());
    const GrayImage after = scene_.Render(lighting.model());
    lighting.SetNominal(scene_.state.data());
    EXPECT_GT(after.mean() - before.mean(), 20.0) << light;
    EXPECT_GE((after - before).minCoeff(), 0.0) << light;
  }
}

// The spot, lit with a narrow cone and no exponent, as the base of the spot tests.
std::vector<LightChange> NarrowSpot() {
  return {Step("spot", LightField::kDiffuse, {0.25, 0.25, 0.25}),
          Step("spot", LightField::kCutoff, {2.0}), Step("spot", LightField::kExponent, {0.0})};
}

TEST_F(LightingRenderTest, SpotPosPutsTheBrightRegionWhereItsAxisMeetsTheTarget) {
  const Eigen::Vector3d moved(0.65, 0.03, 0.6);  // world, m; the authored spot is at (0.6, 0, 0.6)
  std::vector<LightChange> changes = NarrowSpot();
  changes.push_back(Step("spot", LightField::kPos, {moved.x(), moved.y(), moved.z()}, 2.0));
  const LightingOptions options = With(changes);
  const Eigen::Vector3d down(0.0, 0.0, -1.0);
  for (const auto& [t, position] : {std::pair<double, Eigen::Vector3d>{1.9, {0.6, 0.0, 0.6}},
                                    std::pair<double, Eigen::Vector3d>{2.1, moved}}) {
    const Region bright = BrightRegion(scene_.RenderAt(options, t), nominal_);
    const Eigen::Vector2d expected = scene_.Project(scene_.HitTarget(position, down));
    EXPECT_GT(bright.count, 2000) << "t = " << t;
    EXPECT_NEAR(bright.u, expected.x(), 1.5) << "t = " << t;
    EXPECT_NEAR(bright.v, expected.y(), 1.5) << "t = " << t;
  }
  // The light's world position follows the model (mj_camlight ran).
  EpisodeLighting lighting(scene_.world, options, kDuration, 7, kSpec);
  lighting.Update(2.1, scene_.state.data());
  const int spot = mj_name2id(lighting.model(), mjOBJ_LIGHT, "spot");
  EXPECT_NEAR(
      (Eigen::Map<const Eigen::Vector3d>(scene_.state.data()->light_xpos + 3 * spot) - moved)
          .norm(),
      0.0, 1e-12);
  lighting.SetNominal(scene_.state.data());
  EXPECT_NEAR(scene_.state.data()->light_xpos[3 * spot], 0.6, 1e-12);
}

TEST_F(LightingRenderTest, SpotDirTurnsTheBrightRegion) {
  // Tilted 3° towards world −x and 2° towards +y, from 1 s on.
  const Eigen::Vector3d dir =
      Eigen::Vector3d(-std::tan(3 * M_PI / 180), std::tan(2 * M_PI / 180), -1).normalized();
  std::vector<LightChange> changes = NarrowSpot();
  changes.push_back(Step("spot", LightField::kDir, {dir.x(), dir.y(), dir.z()}, 1.0));
  const Region bright = BrightRegion(scene_.RenderAt(With(changes), 1.0), nominal_);
  const Eigen::Vector2d expected = scene_.Project(scene_.HitTarget({0.6, 0.0, 0.6}, dir));
  EXPECT_GT((expected - Eigen::Vector2d(159.5, 119.5)).norm(), 50.0);  // far from where it was
  EXPECT_NEAR(bright.u, expected.x(), 1.5);
  EXPECT_NEAR(bright.v, expected.y(), 1.5);
}

TEST_F(LightingRenderTest, NarrowerCutoffLightsASmallerArea) {
  std::vector<LightChange> changes = NarrowSpot();
  changes.push_back(Step("spot", LightField::kCutoff, {1.25}, 1.0));
  const Region wide = BrightRegion(scene_.RenderAt(With(changes), 0.5), nominal_);
  const Region narrow = BrightRegion(scene_.RenderAt(With(changes), 1.5), nominal_);
  // Disc areas go as tan² of the cutoff.
  const double expected = std::pow(std::tan(1.25 * M_PI / 180) / std::tan(2.0 * M_PI / 180), 2);
  EXPECT_NEAR(static_cast<double>(narrow.count) / wide.count, expected, 0.05);
}

TEST_F(LightingRenderTest, HigherExponentConcentratesTheSpot) {
  std::vector<LightChange> changes = {Step("spot", LightField::kDiffuse, {0.2, 0.2, 0.2}),
                                      Step("spot", LightField::kCutoff, {30.0}),
                                      Step("spot", LightField::kExponent, {0.0}),
                                      Step("spot", LightField::kExponent, {120.0}, 1.0)};
  // The spot above the target centre lights a point θ off its axis with cos^(exponent + 1) θ (the
  // cone's falloff and the surface's incidence): in the corners, θ = atan(0.1836 / 1.099) = 9.48°.
  const double cos_corner = std::cos(std::atan2(0.1836, 1.099));
  for (const auto& [t, exponent] : {std::pair{0.5, 0.0}, std::pair{1.5, 120.0}}) {
    const Eigen::ArrayXXd gain = Gain(scene_.RenderAt(With(changes), t), nominal_);
    const double centre = gain.block(115, 155, 10, 10).mean();
    const double corners = (gain.block(0, 0, 6, 6).mean() + gain.block(0, 314, 6, 6).mean() +
                            gain.block(234, 0, 6, 6).mean() + gain.block(234, 314, 6, 6).mean()) /
                           4.0;
    EXPECT_NEAR(corners / centre, std::pow(cos_corner, exponent + 1.0), 0.04) << exponent;
  }
  // Beyond OpenGL's 128 the exponent is held at 128.
  changes.push_back(Step("spot", LightField::kExponent, {128.0}, 2.0));
  const GrayImage at_limit = scene_.RenderAt(With(changes), 2.5);
  changes.back().value = {128.0};
  changes.push_back(Sine("spot", LightField::kExponent, 3.0, 10.0, {100.0}, 4.0));
  EXPECT_EQ((scene_.RenderAt(With(changes), 4.0) - at_limit).cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(LightingRenderTest, AttenuationUpDarkensTheSpot) {
  std::vector<LightChange> changes = NarrowSpot();
  changes.push_back(Step("spot", LightField::kAttenuation, {1.0, 0.5, 0.0}, 1.0));
  const Eigen::ArrayXXd near_gain = Gain(scene_.RenderAt(With(changes), 0.5), nominal_);
  const Eigen::ArrayXXd far_gain = Gain(scene_.RenderAt(With(changes), 1.5), nominal_);
  const double ratio =
      far_gain.block(100, 140, 40, 40).mean() / near_gain.block(100, 140, 40, 40).mean();
  // OpenGL divides by c0 + c1·d with d = 1.099 m from the spot to the target centre.
  EXPECT_NEAR(ratio, 1.0 / (1.0 + 0.5 * 1.099), 0.03);
}

TEST_F(LightingRenderTest, CastShadowDrawsTheOccludersShadowWhereItProjects) {
  // The occluder held 0.5 m above the target (out of view), so that its shadow falls off the
  // centre.
  Scene& scene = scene_;
  const Eigen::Isometry3d w_T_o = scene.state.TargetPose(scene.world);
  const mjModel* m = scene.world.model();
  const int key = mj_name2id(m, mjOBJ_LIGHT, "key");
  const Eigen::Vector3d dir =
      Eigen::Map<const Eigen::Vector3d>(m->light_dir + 3 * key).normalized();
  const Eigen::Vector3d shadow_at = w_T_o * Eigen::Vector3d(0.05, -0.01, 0.0);
  const Eigen::Vector3d occluder = shadow_at - 0.5 / -dir.z() * dir;
  const LightChange place =
      Step(kOccluderName, LightField::kPos, {occluder.x(), occluder.y(), occluder.z()});
  const GrayImage unshadowed =
      scene.RenderAt(With({Step("key", LightField::kCastShadow, {1.0})}), 1.0);
  const LightingOptions options = With({place, Step("key", LightField::kCastShadow, {1.0}, 1.0)});
  const GrayImage off = scene.RenderAt(options, 0.5);
  EXPECT_EQ((off - nominal_).cwiseAbs().maxCoeff(), 0.0) << "no shadow before castshadow is on";
  const GrayImage on = scene.RenderAt(options, 1.0);
  const Region dark = RegionOf(on.array() < 0.5 * unshadowed.array());
  const Eigen::Vector2d expected = scene.Project(shadow_at);
  // The 4 cm box's shadow: about (0.04 / 0.8) · 870 = 43 px square, a little longer along the
  // light's tilt.
  EXPECT_GT(dark.count, 1500);
  EXPECT_LT(dark.count, 3000);
  EXPECT_NEAR(dark.u, expected.x(), 2.0);
  EXPECT_NEAR(dark.v, expected.y(), 2.0);
}

TEST_F(LightingRenderTest, UpdateDoesNotAllocate) {
  LightingOptions options;
  options.preset = LightingPreset::kMovingShadow;
  EpisodeLighting lighting(scene_.world, options, kDuration, 7, kSpec);
  lighting.Update(0.0, scene_.state.data());
  testing::AllocationGuard guard;
  for (double t = 0.0; t < 2.0; t += 0.04) lighting.Update(t, scene_.state.data());
  EXPECT_EQ(guard.allocations(), 0);
  lighting.SetNominal(scene_.state.data());
}

TEST_F(LightingRenderTest, WorldModelIsNeverModified) {
  std::vector<double> before;
  CurrentLightValues(scene_.world.model(), nullptr, before);
  const std::vector<double> body_pos(
      scene_.world.model()->body_pos,
      scene_.world.model()->body_pos + 3 * scene_.world.model()->nbody);
  LightingOptions options = With({Step("key", LightField::kDiffuse, {0.9, 0.9, 0.9}),
                                  Step(kHeadlightName, LightField::kActive, {1.0})});
  options.randomize.diffuse = {0.5, 1.5};
  options.randomize.pos = {-0.1, 0.1};
  for (LightingPreset preset : {LightingPreset::kThesisVariation, LightingPreset::kMovingShadow}) {
    options.preset = preset;
    EpisodeLighting lighting(scene_.world, options, kDuration, 3, kSpec);
    EXPECT_NE(lighting.model(), scene_.world.model());
    for (double t : {0.0, 5.0, 10.0}) lighting.Update(t, scene_.state.data());
    lighting.SetNominal(scene_.state.data());
  }
  std::vector<double> after;
  CurrentLightValues(scene_.world.model(), nullptr, after);
  EXPECT_EQ(before, after);
  EXPECT_EQ(0, std::memcmp(body_pos.data(), scene_.world.model()->body_pos,
                           body_pos.size() * sizeof(double)));
  EXPECT_EQ((scene_.Render(scene_.world.model()) - nominal_).cwiseAbs().maxCoeff(), 0.0);
}

// ---- Logged values ----

TEST(LightValueNamesTest, NamesAndValuesLineUp) {
  const World& world = Textured().world;
  const std::vector<std::string> names = LightValueNames(world.model());
  std::vector<double> values;
  CurrentLightValues(world.model(), nullptr, values);
  ASSERT_EQ(names.size(), values.size());
  ASSERT_EQ(names.size(), 3u * 22u + 10u + 3u);
  auto at = [&](const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    EXPECT_NE(it, names.end()) << name;
    return it == names.end() ? NAN : values[it - names.begin()];
  };
  EXPECT_EQ(names.front(), "key.diffuse.r");
  EXPECT_NEAR(at("key.diffuse.r"), 0.52, 1e-6);
  EXPECT_NEAR(at("key.ambient.b"), 0.1, 1e-6);
  EXPECT_NEAR(at("spot.pos.z"), 0.6, 1e-12);
  EXPECT_EQ(at("spot.cutoff"), 25.0);
  EXPECT_EQ(at("spot.attenuation.c0"), 1.0);
  EXPECT_EQ(at("fill.castshadow"), 0.0);
  EXPECT_EQ(at("headlight.active"), 0.0);
  EXPECT_EQ(at("occluder.pos.z"), -2.0);

  LightingOptions options;
  options.preset = LightingPreset::kThesisVariation;
  EpisodeLighting lighting(world, options, kDuration, 7, kSpec);
  WorldState state(world);
  lighting.Update(kDuration, state.data());
  CurrentLightValues(lighting.model(), state.data(), values);
  EXPECT_NEAR(at("key.diffuse.g"), 0.52 * kThesisVariationKeyGain, 1e-6);
  EXPECT_NEAR(at("spot.diffuse.r"), kThesisVariationSpotDiffuse, 1e-6);
}

// ---- Randomisation ----

LightRandomization WideRanges() {
  LightRandomization r;
  r.diffuse = {0.8, 1.2};
  r.ambient = {0.5, 1.5};
  r.specular = {0.0, 2.0};
  r.pos = {-0.05, 0.05};
  r.dir_deg = {2.0, 10.0};
  r.attenuation = {0.9, 1.1};
  r.cutoff_deg = {-5.0, 5.0};
  r.exponent = {0.5, 2.0};
  return r;
}

TEST(LightRandomizationTest, UniformUnitUsesTheTop53Bits) {
  // The standard fixes mt19937_64's 10000th output for the default seed: 9981545732273789042.
  std::mt19937_64 generator;
  generator.discard(9999);
  EXPECT_EQ(UniformUnit(generator), static_cast<double>(9981545732273789042ull >> 11) * 0x1.0p-53);
  double sum = 0.0, lo = 1.0, hi = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double u = UniformUnit(generator);
    sum += u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LT(hi, 1.0);
  EXPECT_NEAR(sum / 100000, 0.5, 0.005);
}

TEST(LightRandomizationTest, SameSeedSameValuesDifferentSeedDifferentValues) {
  const World& world = Textured().world;
  LightingOptions options;
  options.randomize = WideRanges();
  options.randomize.seed_offset = 5;
  const EpisodeLighting a(world, options, kDuration, 11, kSpec);
  const EpisodeLighting b(world, options, kDuration, 11, kSpec);
  const EpisodeLighting c(world, options, kDuration, 12, kSpec);
  options.randomize.seed_offset = 6;
  const EpisodeLighting d(world, options, kDuration, 11, kSpec);
  for (int i = 0; i < world.model()->nlight; ++i) {
    EXPECT_EQ(a.base().lights[i].diffuse, b.base().lights[i].diffuse);
    EXPECT_EQ(a.base().lights[i].pos, b.base().lights[i].pos);
    EXPECT_EQ(a.base().lights[i].dir, b.base().lights[i].dir);
    EXPECT_NE(a.draws()[i].diffuse_gain, c.draws()[i].diffuse_gain);
    EXPECT_NE(a.base().lights[i].pos, c.base().lights[i].pos);
    EXPECT_NE(a.draws()[i].dir_azimuth, d.draws()[i].dir_azimuth);
  }
}

TEST(LightRandomizationTest, TenThousandDrawsStayInTheirRanges) {
  const LightRandomization r = WideRanges();
  const LightValues nominal = LightValues::Read(Textured().world.model());
  std::mt19937_64 generator(2024);
  double lo_gain = 10.0, hi_gain = 0.0, lo_tilt = 90.0, hi_tilt = 0.0;
  for (int trial = 0; trial < 10000; ++trial) {
    const std::vector<LightDraw> draws = DrawLightRandomization(3, r, generator);
    LightValues values = nominal;
    ApplyLightDraws(draws, values);
    for (int i = 0; i < 3; ++i) {
      const LightDraw& draw = draws[i];
      const LightParameters& before = nominal.lights[i];
      const LightParameters& light = values.lights[i];
      for (const auto& [gain, range] :
           {std::pair{draw.diffuse_gain, r.diffuse}, std::pair{draw.ambient_gain, r.ambient},
            std::pair{draw.specular_gain, r.specular},
            std::pair{draw.attenuation_gain, r.attenuation},
            std::pair{draw.exponent_gain, r.exponent},
            std::pair{draw.cutoff_offset_deg, r.cutoff_deg}}) {
        ASSERT_GE(gain, range.min);
        ASSERT_LE(gain, range.max);
      }
      lo_gain = std::min(lo_gain, draw.diffuse_gain);
      hi_gain = std::max(hi_gain, draw.diffuse_gain);
      for (int k = 0; k < 3; ++k) {
        ASSERT_NEAR(light.diffuse[k], before.diffuse[k] * draw.diffuse_gain, 1e-12);
        ASSERT_GE(light.pos[k] - before.pos[k], r.pos.min - 1e-12);
        ASSERT_LE(light.pos[k] - before.pos[k], r.pos.max + 1e-12);
      }
      // The tilt is the angle between the authored and the randomised direction.
      const Eigen::Vector3d d0(before.dir.data()), d1(light.dir.data());
      const double tilt =
          std::acos(std::clamp(d0.normalized().dot(d1.normalized()), -1.0, 1.0)) * 180 / M_PI;
      ASSERT_NEAR(tilt, draw.dir_tilt_deg, 1e-6);
      ASSERT_GE(tilt, r.dir_deg.min - 1e-6);
      ASSERT_LE(tilt, r.dir_deg.max + 1e-6);
      ASSERT_NEAR(d1.norm(), 1.0, 1e-12);
      lo_tilt = std::min(lo_tilt, tilt);
      hi_tilt = std::max(hi_tilt, tilt);
      ASSERT_GE(light.cutoff, 0.0);
      ASSERT_LE(light.cutoff, 90.0);
      ASSERT_NEAR(light.cutoff, std::clamp(before.cutoff + draw.cutoff_offset_deg, 0.0, 90.0),
                  1e-12);
    }
  }
  // The draws fill their ranges.
  EXPECT_LT(lo_gain, 0.801);
  EXPECT_GT(hi_gain, 1.199);
  EXPECT_LT(lo_tilt, 2.01);
  EXPECT_GT(hi_tilt, 9.99);
}

TEST(LightRandomizationTest, IdentityRangesKeepTheAuthoredValues) {
  const World& world = Textured().world;
  const EpisodeLighting lighting(world, LightingOptions(), kDuration, 99, kSpec);
  const LightValues authored = LightValues::Read(world.model());
  for (int i = 0; i < world.model()->nlight; ++i) {
    for (LightField field :
         {LightField::kDiffuse, LightField::kAmbient, LightField::kSpecular, LightField::kPos,
          LightField::kDir, LightField::kAttenuation, LightField::kCutoff, LightField::kExponent}) {
      for (int k = 0; k < LightFieldSize(field); ++k) {
        EXPECT_EQ(lighting.base().lights[i].Field(field)[k], authored.lights[i].Field(field)[k]);
      }
    }
  }
}

TEST(LightRandomizationTest, RandomisedGainShowsInTheImage) {
  Scene& scene = Textured();
  const GrayImage nominal = scene.Render(scene.world.model());
  LightingOptions options;
  options.randomize.ambient = {2.0, 2.0};  // a degenerate range: exactly ×2 on every ambient
  EpisodeLighting lighting(scene.world, options, kDuration, 1, kSpec);
  lighting.Update(0.0, scene.state.data());
  const double measured = scene.Render(lighting.model()).mean() / nominal.mean();
  EXPECT_NEAR(measured, DirectionalLight(lighting.model()) / DirectionalLight(scene.world.model()),
              0.015);
  EXPECT_GT(measured, 1.1);
  // I* is taken under the nominal lighting, without the randomisation.
  lighting.SetNominal(scene.state.data());
  EXPECT_EQ((scene.Render(lighting.model()) - nominal).cwiseAbs().maxCoeff(), 0.0);
}

// ---- Presets ----

LightingOptions Preset(LightingPreset preset) {
  LightingOptions options;
  options.preset = preset;
  return options;
}

TEST(LightingPresetTest, OnlyMovingShadowCastsShadows) {
  const World& world = Textured().world;
  for (LightingPreset preset :
       {LightingPreset::kNominal, LightingPreset::kThesisVariation, LightingPreset::kDim,
        LightingPreset::kFlicker, LightingPreset::kMovingShadow}) {
    EpisodeLighting lighting(world, Preset(preset), kDuration, 1, kSpec);
    for (double t = 0.0; t <= kDuration; t += 0.5) {
      lighting.Update(t, nullptr);
      for (int i = 0; i < world.model()->nlight; ++i) {
        const bool expected =
            preset == LightingPreset::kMovingShadow && i == world.FindLight("key", "");
        EXPECT_EQ(lighting.model()->light_castshadow[i] != 0, expected)
            << ToString(preset) << " light " << i << " t = " << t;
      }
    }
  }
  EXPECT_TRUE(PresetChanges(world, LightingPreset::kNominal, kDuration, kSpec).empty());
}

TEST(LightingPresetTest, DimHalvesTheKeyLight) {
  Scene& scene = Textured();
  const GrayImage nominal = scene.Render(scene.world.model());
  const double predicted = PredictedRatio(Preset(LightingPreset::kDim), 1.0);
  EXPECT_NEAR(predicted,
              (0.05 + 0.26 * 0.9806 + 0.1 * 0.8165) / (0.1 + 0.52 * 0.9806 + 0.1 * 0.8165), 1e-3);
  EXPECT_NEAR(scene.RenderAt(Preset(LightingPreset::kDim), 1.0).mean() / nominal.mean(), predicted,
              0.015);
}

TEST(LightingPresetTest, FlickerSwingsTheKeyByFifteenPercentAtThreeHertz) {
  Scene& scene = Textured();
  const GrayImage nominal = scene.Render(scene.world.model());
  const double quarter = 0.25 / kFlickerFrequency;
  for (double t : {quarter, 3 * quarter, 1.0 + quarter}) {
    const double sign = std::sin(2 * M_PI * kFlickerFrequency * t) > 0 ? 1.0 : -1.0;
    const double key = 0.52 * 0.9806 * (1.0 + sign * kFlickerAmplitude);
    const double predicted = (0.1 + key + 0.1 * 0.8165) / (0.1 + 0.52 * 0.9806 + 0.1 * 0.8165);
    EXPECT_NEAR(PredictedRatio(Preset(LightingPreset::kFlicker), t), predicted, 1e-3) << t;
    EXPECT_NEAR(scene.RenderAt(Preset(LightingPreset::kFlicker), t).mean() / nominal.mean(),
                predicted, 0.015)
        << t;
  }
  EXPECT_EQ((scene.RenderAt(Preset(LightingPreset::kFlicker), 2.0 / kFlickerFrequency) - nominal)
                .cwiseAbs()
                .maxCoeff(),
            0.0);
}

// Fraction of the target's pixels at or above 254.5 gray.
double SaturatedFraction(const GrayImage& gray) {
  return (gray.array() >= 254.5).cast<double>().mean();
}

TEST(LightingPresetTest, ThesisVariationSaturatesUnderTwoPercentOfTheTarget) {
  // On a white target the gray is 255 × the light, clamped at 1: a pixel saturates when the light
  // does, whatever the texture, so this bounds every texture's light clipping.
  const LightingOptions options = Preset(LightingPreset::kThesisVariation);
  double worst_white = 0.0, worst_textured = 0.0;
  for (double t = 0.0; t <= kDuration; t += kDuration / 20) {
    worst_white = std::max(worst_white, SaturatedFraction(White().RenderAt(options, t)));
    worst_textured = std::max(worst_textured, SaturatedFraction(Textured().RenderAt(options, t)));
  }
  std::printf(
      "thesis-variation, worst saturated fraction over the episode: white %.4f, procedural %.4f\n",
      worst_white, worst_textured);
  EXPECT_LT(worst_white, 0.02);
  EXPECT_LT(worst_textured, 0.02);
  // The headroom is real: without the spot, the key's 1.3 reaches the image unclipped.
  Scene& white = White();
  const GrayImage nominal = white.Render(white.world.model());
  LightingOptions key_only =
      With({Step("key", LightField::kDiffuse, {0.52 * 1.3, 0.52 * 1.3, 0.52 * 1.3})});
  EXPECT_NEAR(white.RenderAt(key_only, 0.0).mean() / nominal.mean(), PredictedRatio(key_only, 0.0),
              0.01);
  EXPECT_GT(PredictedRatio(key_only, 0.0), 1.2);
}

TEST(LightingPresetTest, ThesisVariationBrightensUnevenlyWithAMovingSpot) {
  Scene& scene = White();
  const LightingOptions options = Preset(LightingPreset::kThesisVariation);
  const GrayImage nominal = scene.Render(scene.world.model());
  const Eigen::Isometry3d w_T_o = scene.state.TargetPose(scene.world);
  // The key's ramp alone, as a reference, to isolate the spot's share.
  LightChange key =
      Ramp("key", LightField::kDiffuse, 0.0, 0.3 * kDuration, {1, 1, 1},
           {kThesisVariationKeyGain, kThesisVariationKeyGain, kThesisVariationKeyGain});
  key.gain = true;
  double previous_u = -1e9;
  for (double t : {0.25 * kDuration, 0.5 * kDuration, 0.75 * kDuration}) {
    const GrayImage changed = scene.RenderAt(options, t);
    const GrayImage key_only = scene.RenderAt(With({key}), t);
    EXPECT_GT(changed.mean() / nominal.mean(), 1.2) << t;
    // The spot's light: strongest near where its axis meets the target, moving along the target's
    // x.
    const Eigen::ArrayXXd spot = changed.array() - key_only.array();
    Eigen::Index row = 0, column = 0;
    spot.maxCoeff(&row, &column);
    const double s = t / kDuration;
    const Eigen::Vector2d expected =
        scene.Project(w_T_o * Eigen::Vector3d((2 * s - 1) * kThesisVariationSpotSweep, 0.0, 0.0));
    const Region bright =
        RegionOf(spot > spot.minCoeff() + 0.8 * (spot.maxCoeff() - spot.minCoeff()));
    EXPECT_NEAR(bright.u, expected.x(), 12.0) << t;
    EXPECT_NEAR(bright.v, expected.y(), 12.0) << t;
    EXPECT_GT(bright.u, previous_u + 40.0) << t;
    previous_u = bright.u;
    // Spatially uneven: the spot adds clearly more at its centre than at the far corners.
    EXPECT_GT(spot.maxCoeff() - spot.minCoeff(), 8.0) << t;
  }
}

TEST(LightingPresetTest, MovingShadowCrossesTheTargetWithTheOccluderOutOfView) {
  Scene& scene = Textured();
  const World& world = scene.world;
  const LightingOptions options = Preset(LightingPreset::kMovingShadow);
  const mjModel* m = world.model();
  const int key = world.FindLight("key", "");
  const Eigen::Vector3d dir =
      Eigen::Map<const Eigen::Vector3d>(m->light_dir + 3 * key).normalized();
  const int occluder_body = mj_name2id(m, mjOBJ_BODY, kOccluderName);
  const int occluder_geom = m->body_geomadr[occluder_body];
  const Eigen::Vector3d half(m->geom_size + 3 * occluder_geom);
  // The reference: the preset with the occluder kept at its parking place (the arm's own shadow
  // shows).
  LightingOptions parked = options;
  const double* rest = m->body_pos + 3 * occluder_body;
  parked.changes.push_back(Step(kOccluderName, LightField::kPos, {rest[0], rest[1], rest[2]}));
  const GrayImage unshadowed = scene.RenderAt(parked, 0.0);
  double previous_u = -1e9;
  int crossings = 0;
  EpisodeLighting lighting(world, options, kDuration, 1, kSpec);
  for (double t = 0.0; t <= kDuration; t += kDuration / 40) {
    lighting.Update(t, scene.state.data());
    const Eigen::Vector3d centre(scene.state.data()->mocap_pos);
    // Out of the camera's view: every corner projects outside the image.
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d p = centre + Eigen::Vector3d((corner & 1 ? 1 : -1) * half.x(),
                                                         (corner & 2 ? 1 : -1) * half.y(),
                                                         (corner & 4 ? 1 : -1) * half.z());
      const Eigen::Vector2d uv = scene.Project(p);
      EXPECT_TRUE(uv.x() < -0.5 || uv.x() > 319.5 || uv.y() < -0.5 || uv.y() > 239.5)
          << "occluder corner in view at t = " << t << ": " << uv.transpose();
    }
    // Out of the arm's way: bounding spheres at least 5 cm apart.
    for (int g = 0; g < m->ngeom; ++g) {
      const int body = m->geom_bodyid[g];
      if (body == occluder_body || m->body_rootid[body] == 0) continue;  // the world's own geoms
      const double gap = (Eigen::Vector3d(scene.state.data()->geom_xpos + 3 * g) - centre).norm() -
                         m->geom_rbound[g] - m->geom_rbound[occluder_geom];
      EXPECT_GT(gap, 0.05) << mj_id2name(m, mjOBJ_GEOM, g) << " at t = " << t;
    }
    const GrayImage gray = scene.Render(lighting.model());
    const Region dark = RegionOf(gray.array() < 0.5 * unshadowed.array());
    const Eigen::Vector2d expected = scene.Project(scene.HitTarget(centre, dir));
    if (expected.x() < -30.0 || expected.x() > 350.0) {
      EXPECT_LT(dark.count, 50) << "t = " << t;  // the shadow is off the image
      continue;
    }
    if (expected.x() < 30.0 || expected.x() > 290.0) continue;  // partly on the image
    ++crossings;
    // Elsewhere the image is the nominal one, and the shadow keeps the ambient light.
    const Eigen::ArrayXXd outside =
        (gray.array() >= 0.5 * unshadowed.array()).select((gray - unshadowed).array().abs(), 0.0);
    EXPECT_LE(outside.maxCoeff(), 1.0) << "t = " << t;
    const auto in_shadow = (gray.array() < 0.5 * unshadowed.array());
    const double shadow_ratio =
        in_shadow.select(gray.array(), 0.0).sum() / in_shadow.select(unshadowed.array(), 0.0).sum();
    EXPECT_NEAR(shadow_ratio, (0.1 + 0.1 * 0.8165) / (0.1 + 0.52 * 0.9806 + 0.1 * 0.8165), 0.03);
    EXPECT_GT(dark.count, 1500) << "t = " << t;
    EXPECT_NEAR(dark.u, expected.x(), 2.0) << "t = " << t;
    EXPECT_NEAR(dark.v, expected.y(), 2.0) << "t = " << t;
    EXPECT_GT(dark.u, previous_u) << "t = " << t;
    previous_u = dark.u;
  }
  lighting.SetNominal(scene.state.data());
  EXPECT_GE(crossings, 20);  // the shadow crosses the image during most of the episode
}

TEST(LightingPresetTest, OccluderStaysOutOfViewAndReachFromTheStartPoses) {
  const World& world = Textured().world;
  const mjModel* m = world.model();
  WorldState state(world);
  const int occluder_body = mj_name2id(m, mjOBJ_BODY, kOccluderName);
  const int occluder_geom = m->body_geomadr[occluder_body];
  const Eigen::Vector3d half(m->geom_size + 3 * occluder_geom);
  EpisodeLighting lighting(world, Preset(LightingPreset::kMovingShadow), kDuration, 1, kSpec);
  for (const testing::NamedCase& start : testing::ThesisCases()) {
    const IkResult ik = SolveCameraPose(
        world, state, StartCameraPose(state.TargetPose(world), testing::kThesisDepth, start.offset),
        world.home());
    ASSERT_TRUE(ik.converged) << start.name << ": " << ik.problem;
    const Eigen::Isometry3d c_T_w = state.CameraPose(world).inverse();
    const Intrinsics& k = world.intrinsics();
    double closest = 1e9;
    for (double t = 0.0; t <= kDuration; t += kDuration / 40) {
      lighting.Update(t, state.data());
      const Eigen::Vector3d centre(state.data()->mocap_pos);
      for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3d p_c =
            c_T_w * (centre + Eigen::Vector3d((corner & 1 ? 1 : -1) * half.x(),
                                              (corner & 2 ? 1 : -1) * half.y(),
                                              (corner & 4 ? 1 : -1) * half.z()));
        const double u = k.fx * p_c.x() / p_c.z() + k.cx, v = k.fy * p_c.y() / p_c.z() + k.cy;
        EXPECT_FALSE(p_c.z() > 0 && u > -0.5 && u < 319.5 && v > -0.5 && v < 239.5)
            << start.name << ": occluder corner in view at t = " << t;
      }
      for (int g = 0; g < m->ngeom; ++g) {
        const int body = m->geom_bodyid[g];
        if (body == occluder_body || m->body_rootid[body] == 0) continue;
        closest =
            std::min(closest, (Eigen::Vector3d(state.data()->geom_xpos + 3 * g) - centre).norm() -
                                  m->geom_rbound[g] - m->geom_rbound[occluder_geom]);
      }
    }
    EXPECT_GT(closest, 0.1) << start.name << ": bounding spheres of the arm and the occluder";
  }
}

// The renderer draws frames lit by directional lights alone on coarse planes: under every preset,
// at several times, its images match those of a renderer that keeps the fine grid for every frame,
// to the gray level, and it is on the fine grid exactly when a positional light shines.
TEST(LightingPresetTest, UniformLightGridKeepsEveryPresetsImages) {
  Scene& scene = Textured();
  render::RendererOptions fine_options;
  fine_options.uniform_light_plane_grid_m = 0.0;
  render::Renderer fine(scene.world.model(), fine_options);
  render::RendererOptions coarse_options;
  coarse_options.min_plane_grid_m = coarse_options.uniform_light_plane_grid_m;
  coarse_options.uniform_light_plane_grid_m = 0.0;
  render::Renderer coarse_everywhere(scene.world.model(), coarse_options);
  render::RenderedImages reference(scene.images.width, scene.images.height);
  const int camera = scene.world.camera_id();
  for (LightingPreset preset :
       {LightingPreset::kNominal, LightingPreset::kThesisVariation, LightingPreset::kDim,
        LightingPreset::kFlicker, LightingPreset::kMovingShadow}) {
    EpisodeLighting lighting(scene.world, Preset(preset), kDuration, 3, kSpec);
    for (double t = 0.0; t <= kDuration; t += kDuration / 4) {
      lighting.Update(t, scene.state.data());
      const GrayImage gray = scene.Render(lighting.model());
      const bool spot_on = preset == LightingPreset::kThesisVariation;
      EXPECT_EQ(scene.renderer.last_frame_on_uniform_light_grid(), !spot_on)
          << ToString(preset) << " t = " << t;
      fine.Render(lighting.model(), scene.state.data(), camera, {}, reference);
      const Eigen::ArrayXXd difference = (gray - reference.gray).array().abs();
      EXPECT_LE(difference.maxCoeff(), 1.0) << ToString(preset) << " t = " << t;
      EXPECT_LT((difference > 0.0).count(), difference.size() / 1000)
          << ToString(preset) << " t = " << t;
      if (spot_on) {
        // The choice matters: coarse planes move the spot's cone beyond rasterisation rounding.
        EXPECT_EQ(difference.maxCoeff(), 0.0) << "t = " << t;
        coarse_everywhere.Render(lighting.model(), scene.state.data(), camera, {}, reference);
        EXPECT_GT((gray - reference.gray).cwiseAbs().maxCoeff(), 2.0) << "t = " << t;
      }
    }
    lighting.SetNominal(scene.state.data());
  }
}

}  // namespace
}  // namespace pvsim::world
