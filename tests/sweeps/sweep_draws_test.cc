// Sweep draws: reproducible from (seed, trial) alone, inside the level's bins, directions spread
// over the sphere, distinct lighting seeds, and trial specs that `pvsim run --set` can repeat
// exactly.
#include "sweeps/sweep_draws.h"

#include <gtest/gtest.h>

#include <set>

#include "core/errors.h"
#include "spec/spec_loader.h"
#include "support/scene.h"

namespace pvsim::sweeps {
namespace {

spec::SweepSpec MakeSweep(world::Range translation_mm, world::Range rotation_deg, int levels,
                          bool random_lighting = false) {
  spec::SweepSpec sweep;
  sweep.translation_mm = translation_mm;
  sweep.rotation_deg = rotation_deg;
  sweep.levels = levels;
  sweep.random_lighting = random_lighting;
  return sweep;
}

void ExpectSameDraw(const TrialDraw& a, const TrialDraw& b) {
  EXPECT_EQ(a.trial, b.trial);
  EXPECT_EQ(a.level, b.level);
  EXPECT_EQ(a.translation_m, b.translation_m);
  EXPECT_EQ(a.rotation_deg, b.rotation_deg);
  EXPECT_EQ(a.translation_norm_mm, b.translation_norm_mm);
  EXPECT_EQ(a.rotation_norm_deg, b.rotation_norm_deg);
  EXPECT_EQ(a.random_lighting, b.random_lighting);
  EXPECT_EQ(a.lighting_seed_offset, b.lighting_seed_offset);
}

TEST(SweepDrawsTest, LevelBinsSplitTheRangesEvenlyAndCoverThem) {
  const spec::SweepSpec sweep = MakeSweep({10.0, 110.0}, {0.0, 47.0}, 5);
  for (int level = 0; level < 5; ++level) {
    const LevelBin bin = MakeLevelBin(sweep, level);
    EXPECT_NEAR(bin.translation_mm.min, 10.0 + 20.0 * level, 1e-12);
    EXPECT_NEAR(bin.translation_mm.max, 10.0 + 20.0 * (level + 1), 1e-12);
    EXPECT_NEAR(bin.rotation_deg.max - bin.rotation_deg.min, 47.0 / 5, 1e-12);
    if (level > 0) {
      EXPECT_EQ(bin.translation_mm.min, MakeLevelBin(sweep, level - 1).translation_mm.max);
    }
  }
  EXPECT_EQ(MakeLevelBin(sweep, 4).translation_mm.max, 110.0);
  EXPECT_EQ(MakeLevelBin(sweep, 4).rotation_deg.max, 47.0);
  EXPECT_THROW(MakeLevelBin(sweep, 5), InternalError);
  EXPECT_THROW(MakeLevelBin(sweep, -1), InternalError);
}

TEST(SweepDrawsTest, TrialsCycleThroughTheLevels) {
  const spec::SweepSpec sweep = MakeSweep({0.0, 50.0}, {0.0, 20.0}, 3);
  EXPECT_EQ(LevelOfTrial(sweep, 0), 0);
  EXPECT_EQ(LevelOfTrial(sweep, 1), 1);
  EXPECT_EQ(LevelOfTrial(sweep, 2), 2);
  EXPECT_EQ(LevelOfTrial(sweep, 3), 0);
  EXPECT_EQ(DrawTrial(sweep, 4, 7).level, 1);
}

TEST(SweepDrawsTest, DrawsAreAPureFunctionOfSeedAndTrial) {
  const spec::SweepSpec sweep = MakeSweep({0.0, 110.0}, {0.0, 47.0}, 5, /*random_lighting=*/true);
  // Drawing trial 37 alone, after others, or in reverse order gives the same numbers.
  const TrialDraw alone = DrawTrial(sweep, 12, 37);
  for (int trial = 0; trial < 37; ++trial) DrawTrial(sweep, 12, trial);
  ExpectSameDraw(DrawTrial(sweep, 12, 37), alone);
  for (int trial = 100; trial >= 0; --trial) {
    if (trial == 37) ExpectSameDraw(DrawTrial(sweep, 12, trial), alone);
  }
  // Other seeds and other trials give other draws.
  EXPECT_NE(DrawTrial(sweep, 13, 37).translation_m, alone.translation_m);
  EXPECT_NE(DrawTrial(sweep, 12, 38).translation_m, alone.translation_m);
  EXPECT_NE(DrawTrial(sweep, 12, 42).translation_m,
            alone.translation_m);  // same level, other trial
}

TEST(SweepDrawsTest, PinnedValuesGuardAgainstSilentChangesOfTheGenerator) {
  // The draws define every published sweep: changing the generator must be a deliberate act.
  const spec::SweepSpec sweep = MakeSweep({0.0, 110.0}, {0.0, 47.0}, 5, /*random_lighting=*/true);
  const TrialDraw draw = DrawTrial(sweep, 1, 0);
  EXPECT_EQ(draw.level, 0);
  EXPECT_NEAR(draw.translation_norm_mm, 18.42965382226613, 1e-9);
  EXPECT_NEAR(draw.rotation_norm_deg, 6.700681175763005, 1e-9);
  EXPECT_NEAR(draw.translation_m.x(), -0.012245112557588336, 1e-12);
  EXPECT_NEAR(draw.rotation_deg.y(), 6.456848367267886, 1e-9);
}

TEST(SweepDrawsTest, MagnitudesStayInsideTheLevelBinsForEveryLevelCount) {
  for (int levels : {1, 2, 5, 7}) {
    const spec::SweepSpec sweep = MakeSweep({5.0, 120.0}, {1.0, 60.0}, levels);
    for (int trial = 0; trial < 700; ++trial) {
      const TrialDraw draw = DrawTrial(sweep, 99, trial);
      const LevelBin bin = MakeLevelBin(sweep, draw.level);
      ASSERT_EQ(draw.level, trial % levels);
      ASSERT_GE(draw.translation_norm_mm, bin.translation_mm.min) << "trial " << trial;
      ASSERT_LE(draw.translation_norm_mm, bin.translation_mm.max) << "trial " << trial;
      ASSERT_GE(draw.rotation_norm_deg, bin.rotation_deg.min) << "trial " << trial;
      ASSERT_LE(draw.rotation_norm_deg, bin.rotation_deg.max) << "trial " << trial;
      ASSERT_NEAR(draw.translation_m.norm() * 1e3, draw.translation_norm_mm, 1e-9);
      ASSERT_NEAR(draw.rotation_deg.norm(), draw.rotation_norm_deg, 1e-9);
    }
  }
}

TEST(SweepDrawsTest, MagnitudesFillTheBinAndDirectionsCoverTheSphere) {
  const spec::SweepSpec sweep = MakeSweep({0.0, 100.0}, {0.0, 40.0}, 1);
  constexpr int kTrials = 4000;
  Eigen::Vector3d mean_direction = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_square = Eigen::Vector3d::Zero();
  double mean_norm = 0.0;
  int upper_half = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const TrialDraw draw = DrawTrial(sweep, 3, trial);
    const Eigen::Vector3d direction = draw.rotation_deg / draw.rotation_norm_deg;
    mean_direction += direction / kTrials;
    mean_square += direction.cwiseAbs2() / kTrials;
    mean_norm += draw.translation_norm_mm / kTrials;
    if (draw.translation_m.z() > 0.0) ++upper_half;
  }
  // Uniform on the sphere: zero mean, each squared component 1/3; uniform magnitude: mean 50 mm.
  EXPECT_LT(mean_direction.norm(), 0.05);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(mean_square[i], 1.0 / 3.0, 0.03) << "axis " << i;
  EXPECT_NEAR(mean_norm, 50.0, 2.0);
  EXPECT_NEAR(upper_half, kTrials / 2, 150);
}

TEST(SweepDrawsTest, RandomLightingGivesEachTrialItsOwnSeedAndLeavesOffsetsAlone) {
  const spec::SweepSpec with = MakeSweep({0.0, 50.0}, {0.0, 20.0}, 2, /*random_lighting=*/true);
  const spec::SweepSpec without = MakeSweep({0.0, 50.0}, {0.0, 20.0}, 2, /*random_lighting=*/false);
  std::set<std::int64_t> offsets;
  for (int trial = 0; trial < 200; ++trial) {
    const TrialDraw lit = DrawTrial(with, 5, trial);
    const TrialDraw plain = DrawTrial(without, 5, trial);
    EXPECT_TRUE(lit.random_lighting);
    EXPECT_FALSE(plain.random_lighting);
    EXPECT_GE(lit.lighting_seed_offset, 0);
    EXPECT_EQ(lit.translation_m, plain.translation_m);
    EXPECT_EQ(lit.rotation_deg, plain.rotation_deg);
    offsets.insert(lit.lighting_seed_offset);
  }
  EXPECT_EQ(offsets.size(), 200u);
}

TEST(SweepDrawsTest, TrialSpecUsesTheDrawAsThetaUAndKeepsTheFrame) {
  spec::EpisodeSpec base = spec::LoadSpec(testing::SourcePath("scenes/sweeps/convergence.yaml"),
                                          {"start.frame=camera"}, PVSIM_SOURCE_DIR);
  base.sweep.random_lighting = true;
  const TrialDraw draw = DrawTrial(base.sweep, 21, 3);
  const spec::EpisodeSpec spec = MakeTrialSpec(base, 21, draw);
  EXPECT_EQ(spec.seed, 21);
  EXPECT_EQ(spec.start.translation, draw.translation_m);
  EXPECT_EQ(spec.start.rotation_deg, draw.rotation_deg);
  EXPECT_EQ(spec.start.rotation, world::RotationConvention::kThetaU);
  EXPECT_EQ(spec.start.frame, world::OffsetFrame::kCamera);
  EXPECT_EQ(spec.lighting.randomize.seed_offset, draw.lighting_seed_offset);
  EXPECT_EQ(spec.features.type, base.features.type);
}

TEST(SweepDrawsTest, SetArgumentsRepeatTheTrialSpecExactly) {
  const spec::EpisodeSpec base =
      spec::LoadSpec(testing::SourcePath("scenes/sweeps/convergence.yaml"), {}, PVSIM_SOURCE_DIR);
  spec::SweepSpec sweep = base.sweep;
  sweep.random_lighting = true;
  for (int trial : {0, 4, 11}) {
    const TrialDraw draw = DrawTrial(sweep, 8, trial);
    const spec::EpisodeSpec expected = MakeTrialSpec(base, 8, draw);
    const spec::EpisodeSpec repeated =
        spec::LoadSpec(testing::SourcePath("scenes/sweeps/convergence.yaml"),
                       TrialSetArguments(8, draw), PVSIM_SOURCE_DIR);
    EXPECT_TRUE(repeated == expected) << "trial " << trial;
  }
}

}  // namespace
}  // namespace pvsim::sweeps
