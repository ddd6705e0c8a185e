// Sweeps end to end on the real scene (tiny: a few trials of a few iterations): shards merged equal
// the unsharded sweep, job counts do not change results, a stopped sweep resumes to the same
// results, unreachable starts are recorded, and folders of another sweep are refused.
#include "sweeps/sweep_runner.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "core/errors.h"
#include "spec/spec_loader.h"
#include "support/redundant_arm.h"
#include "support/scene.h"
#include "sweeps/sweep_merge.h"

namespace pvsim::sweeps {
namespace {

namespace fs = std::filesystem;

constexpr int kTrials = 5;
// scenes/sweeps/convergence.yaml's controllers, in order: pvs, lwt-thesis, lwt.
constexpr int kControllers = 3;
constexpr std::int64_t kSeed = 17;

// The convergence sweep, cut to a few iterations per episode.
spec::EpisodeSpec TinySpec(std::vector<std::string> sets = {}) {
  sets.insert(sets.begin(), "stop.max_iterations=6");
  return spec::LoadSpec(testing::SourcePath("scenes/sweeps/convergence.yaml"), sets,
                        PVSIM_SOURCE_DIR);
}

SweepOptions Options(const std::string& out_dir, int jobs = 1, int shard_index = 0,
                     int shard_count = 1) {
  SweepOptions options;
  options.trials = kTrials;
  options.seed = kSeed;
  options.jobs = jobs;
  options.shard_index = shard_index;
  options.shard_count = shard_count;
  options.out_dir = out_dir;
  return options;
}

void ExpectSameRecords(const std::vector<TrialRecord>& expected,
                       const std::vector<TrialRecord>& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_TRUE(SameResult(expected[i], actual[i]))
        << "record " << i << ": trial " << actual[i].draw.trial << " " << actual[i].controller
        << " " << actual[i].outcome() << " vs " << expected[i].outcome();
  }
}

/// Sets the interrupt flag once `after` episodes have finished in this run.
class InterruptAfter : public SweepProgressObserver {
 public:
  InterruptAfter(int after, std::atomic<bool>& flag) : after_(after), flag_(flag) {}
  void OnProgress(const SweepProgress& progress) override {
    if (progress.run_now >= after_) flag_.store(true);
  }

 private:
  int after_;
  std::atomic<bool>& flag_;
};

class SweepRunnerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() /
                         ("pvsim_sweep_runner_test_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    reference_ = new SweepReport(RunSweep(TinySpec(), Options(Dir("reference"))));
    reference_records_ =
        new std::vector<TrialRecord>(ReadTrialRecords(Dir("reference/trials.jsonl"), false));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete reference_records_;
    delete reference_;
    delete root_;
  }

  static std::string Dir(const std::string& name) { return (*root_ / name).string(); }

  static fs::path* root_;
  static SweepReport* reference_;
  static std::vector<TrialRecord>* reference_records_;
};

fs::path* SweepRunnerTest::root_ = nullptr;
SweepReport* SweepRunnerTest::reference_ = nullptr;
std::vector<TrialRecord>* SweepRunnerTest::reference_records_ = nullptr;

TEST_F(SweepRunnerTest, ReferenceSweepRecordsEveryTrialUnderEveryController) {
  EXPECT_TRUE(reference_->complete);
  EXPECT_EQ(reference_->episodes, kControllers * kTrials);
  EXPECT_EQ(reference_->ran, kControllers * kTrials);
  ASSERT_EQ(reference_records_->size(), std::size_t{kControllers} * kTrials);
  for (int trial = 0; trial < kTrials; ++trial) {
    const TrialRecord& pvs = (*reference_records_)[kControllers * trial];
    const TrialRecord& lwt = (*reference_records_)[kControllers * trial + kControllers - 1];
    EXPECT_EQ(pvs.controller, "pvs");
    EXPECT_EQ((*reference_records_)[kControllers * trial + 1].controller, "lwt-thesis");
    EXPECT_EQ(lwt.controller, "lwt");
    EXPECT_EQ(pvs.draw.trial, trial);
    // Every controller starts from the same draw, hence the same initial pose error.
    EXPECT_EQ(pvs.draw.translation_m, lwt.draw.translation_m);
    EXPECT_NEAR(pvs.result.initial_error.translation_norm_mm,
                lwt.result.initial_error.translation_norm_mm, 1e-9);
    EXPECT_EQ(pvs.draw.level, trial % 5);
    if (pvs.reachable) {
      EXPECT_LE(pvs.result.iterations, 6);
    }
  }
  for (const char* name : {"sweep.json", "spec.yaml", "trials.jsonl", "trials.csv", "results.csv",
                           "results.json", "results.md"}) {
    EXPECT_TRUE(fs::exists(Dir("reference") + "/" + name)) << name;
  }
  EXPECT_EQ(reference_->results.complete_trials, kTrials);
}

TEST_F(SweepRunnerTest, SevenJointArmSweepsOnTheSameDraws) {
  const testing::PandaLikeArm panda;
  const SweepReport report =
      RunSweep(TinySpec({"arm=" + panda.mjcf()}), Options(Dir("seven_joints"), 2));
  EXPECT_TRUE(report.complete);
  const std::vector<TrialRecord> records =
      ReadTrialRecords(Dir("seven_joints/trials.jsonl"), false);
  ASSERT_EQ(records.size(), reference_records_->size());
  int ran = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    // The draws are the spec's and the seed's, not the arm's: the same starts as the UR10e's.
    EXPECT_EQ(records[i].draw.translation_m, (*reference_records_)[i].draw.translation_m);
    EXPECT_EQ(records[i].controller, (*reference_records_)[i].controller);
    if (!records[i].reachable) continue;
    ++ran;
    EXPECT_NEAR(records[i].result.initial_error.translation_norm_mm,
                (*reference_records_)[i].result.initial_error.translation_norm_mm, 1e-6);
    EXPECT_LE(records[i].result.iterations, 6);
  }
  EXPECT_GT(ran, 0);
}

TEST_F(SweepRunnerTest, ThreeShardsMergedEqualTheUnshardedSweep) {
  std::vector<std::string> shards;
  int episodes = 0;
  for (int index = 0; index < 3; ++index) {
    shards.push_back(Dir("shard" + std::to_string(index)));
    const SweepReport report = RunSweep(TinySpec(), Options(shards.back(), 1, index, 3));
    EXPECT_TRUE(report.complete);
    episodes += report.episodes;
  }
  EXPECT_EQ(episodes, kControllers * kTrials);
  const MergeReport merged = MergeSweeps(shards, Dir("merged"));
  EXPECT_TRUE(merged.complete);
  EXPECT_EQ(merged.duplicates, 0);
  ExpectSameRecords(*reference_records_, ReadTrialRecords(Dir("merged/trials.jsonl"), false));
  ASSERT_EQ(merged.results.groups.size(), reference_->results.groups.size());
  for (std::size_t g = 0; g < merged.results.groups.size(); ++g) {
    const GroupResult& a = merged.results.groups[g];
    const GroupResult& b = reference_->results.groups[g];
    EXPECT_EQ(a.passed, b.passed);
    EXPECT_EQ(a.ran, b.ran);
    EXPECT_EQ(a.outcomes, b.outcomes);
    EXPECT_EQ(a.translation_error_mm.median, b.translation_error_mm.median);
    EXPECT_EQ(a.iterations.p95, b.iterations.p95);
  }
  // The merged folder reads as the unsharded sweep: the same spec and seed resume there with
  // nothing to do.
  const SweepReport rerun = RunSweep(TinySpec(), Options(Dir("merged")));
  EXPECT_EQ(rerun.ran, 0);
  EXPECT_TRUE(rerun.complete);
  // Merging a shard twice (overlap with equal results) is fine.
  EXPECT_EQ(
      MergeSweeps({shards[0], shards[0], shards[1], shards[2]}, Dir("merged-again")).duplicates,
      ReadTrialRecords(shards[0] + "/trials.jsonl", false).size());
}

TEST_F(SweepRunnerTest, TwoJobsGiveTheSameRecordsAsOne) {
  const SweepReport report = RunSweep(TinySpec(), Options(Dir("jobs2"), 2));
  EXPECT_TRUE(report.complete);
  ExpectSameRecords(*reference_records_, ReadTrialRecords(Dir("jobs2/trials.jsonl"), false));
}

// The reference and the two-job sweep ran in forked worker processes; threads of this process must
// give the same records.
TEST_F(SweepRunnerTest, WorkerThreadsGiveTheSameRecordsAsWorkerProcesses) {
  SweepOptions options = Options(Dir("threads2"), 2);
  options.worker_processes = false;
  const SweepReport report = RunSweep(TinySpec(), options);
  EXPECT_TRUE(report.complete);
  ExpectSameRecords(*reference_records_, ReadTrialRecords(Dir("threads2/trials.jsonl"), false));
}

TEST_F(SweepRunnerTest, ALimitedSweepResumesToTheSameResults) {
  SweepOptions options = Options(Dir("limited"));
  options.limit = 3;
  const SweepReport first = RunSweep(TinySpec(), options);
  EXPECT_FALSE(first.complete);
  EXPECT_EQ(first.ran, 3);
  EXPECT_EQ(ReadTrialRecords(Dir("limited/trials.jsonl"), false).size(), 3u);
  options.limit = 0;
  const SweepReport second = RunSweep(TinySpec(), options);
  EXPECT_TRUE(second.complete);
  EXPECT_EQ(second.skipped, 3);
  EXPECT_EQ(second.ran, kControllers * kTrials - 3);
  ExpectSameRecords(*reference_records_, ReadTrialRecords(Dir("limited/trials.jsonl"), false));
}

TEST_F(SweepRunnerTest, AnInterruptedSweepKeepsOnlyFinishedEpisodesAndResumes) {
  std::atomic<bool> interrupt{false};
  InterruptAfter observer(2, interrupt);
  const SweepReport first =
      RunSweep(TinySpec(), Options(Dir("interrupted"), 2), &observer, &interrupt);
  EXPECT_FALSE(first.complete);
  EXPECT_GE(first.ran, 2);
  EXPECT_LT(first.ran, kControllers * kTrials);
  const std::vector<TrialRecord> partial = ReadTrialRecords(Dir("interrupted/trials.jsonl"), false);
  EXPECT_EQ(static_cast<int>(partial.size()), first.ran);
  for (const TrialRecord& record : partial) EXPECT_NE(record.outcome(), "interrupted");
  const SweepReport second = RunSweep(TinySpec(), Options(Dir("interrupted"), 2));
  EXPECT_TRUE(second.complete);
  ExpectSameRecords(*reference_records_, ReadTrialRecords(Dir("interrupted/trials.jsonl"), false));
}

TEST_F(SweepRunnerTest, ARerunWithAnotherSeedOrSpecIsRefused) {
  SweepOptions options = Options(Dir("reference"));
  options.seed = kSeed + 1;
  try {
    RunSweep(TinySpec(), options);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.field(), "--seed");
    EXPECT_NE(error.problem().find("holds the sweep with --seed 17, not 18"), std::string::npos)
        << error.what();
  }
  try {
    RunSweep(TinySpec({"control.lambda=20"}), Options(Dir("reference")));
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(error.problem().find("holds a sweep of another spec"), std::string::npos)
        << error.what();
    EXPECT_NE(error.problem().find("lambda"), std::string::npos) << error.what();
  }
}

TEST_F(SweepRunnerTest, MergingShardsOfDifferentSweepsIsRefused) {
  SweepOptions options = Options(Dir("other-seed"), 1, 0, 3);
  options.seed = kSeed + 5;
  options.limit = 1;
  RunSweep(TinySpec(), options);
  try {
    MergeSweeps({Dir("reference"), Dir("other-seed")}, Dir("bad-merge"));
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.field(), "seed");
    EXPECT_NE(error.problem().find("seed 22, not 17"), std::string::npos) << error.what();
  }
  SweepOptions other_spec = Options(Dir("other-spec"), 1, 1, 3);
  other_spec.limit = 1;
  RunSweep(TinySpec({"stop.max_iterations=4"}), other_spec);
  try {
    MergeSweeps({Dir("reference"), Dir("other-spec")}, Dir("bad-merge"));
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(error.problem().find("a different spec"), std::string::npos) << error.what();
  }
  EXPECT_FALSE(fs::exists(Dir("bad-merge")));
}

TEST_F(SweepRunnerTest, MergingShardsThatDisagreeOnATrialIsRefused) {
  const std::string shard = Dir("tampered");
  fs::create_directories(shard);
  fs::copy(Dir("reference"), shard,
           fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  std::vector<TrialRecord> records = ReadTrialRecords(shard + "/trials.jsonl", false);
  records[3].result.iterations += 1;
  std::ofstream out(shard + "/trials.jsonl", std::ios::trunc);
  for (const TrialRecord& record : records) out << TrialJsonLine(record);
  out.close();
  try {
    MergeSweeps({Dir("reference"), shard}, Dir("bad-merge-2"));
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(error.problem().find("the shards disagree"), std::string::npos) << error.what();
  }
}

TEST_F(SweepRunnerTest, UnreachableStartsAreRecordedAsTheirOwnOutcome) {
  // Start offsets of 1.5 m from a camera 0.8 m above the target: out of the UR10e's reach.
  const SweepReport report =
      RunSweep(TinySpec({"sweep.translation_mm=[1500, 1600]", "sweep.levels=1"}),
               Options(Dir("unreachable")));
  EXPECT_TRUE(report.complete);
  const std::vector<TrialRecord> records = ReadTrialRecords(Dir("unreachable/trials.jsonl"), false);
  ASSERT_EQ(records.size(), std::size_t{kControllers} * kTrials);
  int unreachable = 0;
  for (const TrialRecord& record : records) {
    if (record.reachable) continue;
    ++unreachable;
    EXPECT_EQ(record.outcome(), kUnreachableOutcome);
    EXPECT_FALSE(record.result.passed);
    EXPECT_EQ(record.result.iterations, 0);
    EXPECT_NE(record.result.detail.find("start pose unreachable"), std::string::npos)
        << record.result.detail;
  }
  EXPECT_GE(unreachable, 2);
  const GroupResult& all = report.results.groups[1];  // pvs, all levels
  EXPECT_EQ(all.unreachable + all.ran, kTrials);
  EXPECT_EQ(all.outcomes.at(kUnreachableOutcome), unreachable / kControllers);
}

TEST_F(SweepRunnerTest, RandomLightingDrawsOtherLightPerTrial) {
  const std::vector<std::string> sets = {
      "sweep.controllers=[{name: lwt, set: {features.type: lwt}}]",
      "lighting.randomize.diffuse=[0.5, 1.5]", "stop.max_iterations=2"};
  std::vector<std::string> lit_sets = sets;
  lit_sets.push_back("sweep.random_lighting=true");
  SweepOptions options = Options(Dir("lit"));
  options.trials = 2;
  RunSweep(TinySpec(lit_sets), options);
  options.out_dir = Dir("unlit");
  RunSweep(TinySpec(sets), options);
  const std::vector<TrialRecord> lit = ReadTrialRecords(Dir("lit/trials.jsonl"), false);
  const std::vector<TrialRecord> unlit = ReadTrialRecords(Dir("unlit/trials.jsonl"), false);
  ASSERT_EQ(lit.size(), 2u);
  ASSERT_EQ(unlit.size(), 2u);
  EXPECT_TRUE(lit[0].draw.random_lighting);
  EXPECT_NE(lit[0].draw.lighting_seed_offset, lit[1].draw.lighting_seed_offset);
  EXPECT_FALSE(unlit[0].draw.random_lighting);
  for (int i = 0; i < 2; ++i) {
    // Same start pose, other light: the same pose error but another image error.
    EXPECT_EQ(lit[i].draw.translation_m, unlit[i].draw.translation_m);
    EXPECT_NEAR(lit[i].result.initial_error.translation_norm_mm,
                unlit[i].result.initial_error.translation_norm_mm, 1e-9);
    EXPECT_NE(lit[i].result.initial_error_norm, unlit[i].result.initial_error_norm);
  }
}

TEST_F(SweepRunnerTest, RandomLightingWithoutRangesIsAnInputError) {
  try {
    RunSweep(TinySpec({"sweep.random_lighting=true"}), Options(Dir("no-ranges")));
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.field(), "sweep.random_lighting");
    EXPECT_NE(error.problem().find("lighting.randomize has no range"), std::string::npos);
  }
}

TEST_F(SweepRunnerTest, BadOptionsAreInputErrorsNamingTheFlag) {
  auto field_of = [](const SweepOptions& options) {
    try {
      CheckSweepOptions(options);
    } catch (const InputError& error) {
      return error.field() + ": " + error.problem();
    }
    return std::string();
  };
  SweepOptions options = Options(Dir("bad"));
  EXPECT_EQ(field_of(options), "");
  options.trials = 0;
  EXPECT_EQ(field_of(options), "--trials: must be in [1, 1000000], got 0");
  options.trials = kMaxSweepTrials + 1;  // Python reaches this check with any int
  EXPECT_EQ(field_of(options), "--trials: must be in [1, 1000000], got 1000001");
  options.trials = 1;
  options = Options(Dir("bad"), 1, 3, 3);
  EXPECT_EQ(field_of(options), "--shard: index out of range: 3/3 (expected i/n with 0 ≤ i < n)");
  options = Options(Dir("bad"), 0);
  EXPECT_EQ(field_of(options).rfind("--jobs: ", 0), 0u);
  options = Options(Dir("bad"));
  options.seed = -2;
  EXPECT_EQ(field_of(options).rfind("--seed: ", 0), 0u);
  EXPECT_FALSE(fs::exists(Dir("bad")));
}

}  // namespace
}  // namespace pvsim::sweeps
