// Sweep records and folders: lossless JSON lines, a cut-off last line dropped on resume, folders of
// another sweep refused with a message naming the flag, logs that are symbolic links refused, the
// shard split, and the merge's completeness count.
#include "sweeps/sweep_directory.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/errors.h"
#include "sweeps/sweep_merge.h"

namespace pvsim::sweeps {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TrialRecord ExampleRecord(int trial, const std::string& controller) {
  TrialRecord record;
  record.seed = 3;
  record.controller = controller;
  record.draw.trial = trial;
  record.draw.level = trial % 2;
  record.draw.translation_m = Eigen::Vector3d(0.1 / 3.0, -0.02, 1e-17);
  record.draw.rotation_deg = Eigen::Vector3d(1.0 / 7.0, 2.5, -3.25);
  record.draw.translation_norm_mm = record.draw.translation_m.norm() * 1e3;
  record.draw.rotation_norm_deg = record.draw.rotation_deg.norm();
  record.draw.random_lighting = true;
  record.draw.lighting_seed_offset = 4611686018427387903LL;
  record.result.outcome = episode::Outcome::kConverged;
  record.result.passed = true;
  record.result.iterations = 123 + trial;
  record.result.initial_error.translation_mm = Eigen::Vector3d(100.0 / 3.0, 2, 3);
  record.result.initial_error.translation_norm_mm =
      record.result.initial_error.translation_mm.norm();
  record.result.final_error.rotation_deg = Eigen::Vector3d(1e-5, -2e-5, 3.3e-6);
  record.result.final_error.rotation_norm_deg = record.result.final_error.rotation_deg.norm();
  record.result.initial_error_norm = 5692.456915429471;
  record.result.final_error_norm = std::numeric_limits<double>::quiet_NaN();
  record.result.wall_time_s = 1.25;
  record.result.timing_ms.render = 6.5;
  record.result.detail = "the camera settled, \"quoted\", with a comma";
  record.run_sets = {"seed=3", "features.type=pvs"};
  return record;
}

SweepManifest ExampleManifest() {
  SweepManifest manifest;
  manifest.version = "0.1.0";
  manifest.spec_path = "scenes/sweeps/x.yaml";
  manifest.spec_yaml = "seed: 1\nscene: /a/b.xml\nfeatures:\n  type: lwt\n";
  manifest.seed = 3;
  manifest.trials = 10;
  manifest.shard_index = 0;
  manifest.shard_count = 1;
  manifest.controllers = {"pvs", "lwt"};
  manifest.sweep.levels = 2;
  return manifest;
}

class SweepDirectoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ =
        fs::temp_directory_path() / ("pvsim_sweep_directory_test_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  std::string Dir(const std::string& name) const { return (root_ / name).string(); }

  // The InputError message of opening `dir` for `manifest`, or "" when it opens.
  static std::string OpenError(const std::string& dir, const SweepManifest& manifest) {
    try {
      SweepDirectory directory(dir, manifest);
    } catch (const InputError& error) {
      return error.what();
    }
    return "";
  }

  fs::path root_;
};

TEST_F(SweepDirectoryTest, JsonLineRoundTripsEveryValueExactly) {
  const TrialRecord record = ExampleRecord(4, "lwt");
  const std::string line = TrialJsonLine(record);
  ASSERT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find('\n'), line.size() - 1);  // one line
  const TrialRecord back = ParseTrialJson(line, "trials.jsonl", 1);
  EXPECT_TRUE(SameResult(record, back));
  EXPECT_EQ(back.draw.translation_m, record.draw.translation_m);
  EXPECT_EQ(back.draw.lighting_seed_offset, record.draw.lighting_seed_offset);
  EXPECT_TRUE(std::isnan(back.result.final_error_norm));
  EXPECT_EQ(back.result.wall_time_s, 1.25);
  EXPECT_EQ(back.result.timing_ms.render, 6.5);
  EXPECT_EQ(back.result.detail, record.result.detail);
  EXPECT_EQ(back.run_sets, record.run_sets);

  TrialRecord changed = record;
  changed.result.iterations += 1;
  EXPECT_FALSE(SameResult(record, changed));
  changed = record;
  changed.result.wall_time_s = 99.0;  // timing differs from run to run: not a different result
  EXPECT_TRUE(SameResult(record, changed));
}

TEST_F(SweepDirectoryTest, MalformedLineNamesFileAndLine) {
  try {
    ParseTrialJson("{\"trial\": 1}", "out/trials.jsonl", 7);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).rfind("out/trials.jsonl: line 7: not a trial record", 0),
              0u)
        << error.what();
  }
}

TEST_F(SweepDirectoryTest, OutcomesRoundTripAndAnUnknownOneIsRefused) {
  TrialRecord record = ExampleRecord(1, "pvs");
  record.result.outcome = episode::Outcome::kTargetLost;
  EXPECT_EQ(ParseTrialJson(TrialJsonLine(record), "t", 1).outcome(), "target_lost");
  const TrialRecord unreachable = MakeUnreachableRecord(1, "pvs", record.draw, "too far");
  const TrialRecord back = ParseTrialJson(TrialJsonLine(unreachable), "t", 1);
  EXPECT_FALSE(back.reachable);
  EXPECT_EQ(back.outcome(), kUnreachableOutcome);
  EXPECT_EQ(back.result.detail, "too far");
  EXPECT_TRUE(std::isnan(back.result.final_error.translation_norm_mm));
  std::string line = TrialJsonLine(record);
  const std::string::size_type at = line.find("target_lost");
  ASSERT_NE(at, std::string::npos);
  line.replace(at, 11, "lost_target");
  try {
    ParseTrialJson(line, "out/trials.jsonl", 3);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              "out/trials.jsonl: line 3: not a trial record: unknown outcome \"lost_target\"");
  }
}

TEST_F(SweepDirectoryTest, TheStartBranchRoundTripsAndARecordWithoutItIsUnchecked) {
  TrialRecord record = ExampleRecord(1, "lwt");
  EXPECT_NE(TrialJsonLine(record).find("\"start_branch\":null"), std::string::npos);
  EXPECT_NE(TrialCsvRow(record).find(",6.5,,\""), std::string::npos) << TrialCsvRow(record);
  record.result.start_branch = episode::StartBranch::kOther;
  const std::string line = TrialJsonLine(record);
  EXPECT_EQ(ParseTrialJson(line, "t", 1).result.start_branch, episode::StartBranch::kOther);
  EXPECT_NE(TrialCsvRow(record).find(",6.5,other,\""), std::string::npos) << TrialCsvRow(record);
  TrialRecord desired = record;
  desired.result.start_branch = episode::StartBranch::kDesired;
  EXPECT_FALSE(SameResult(record, desired));

  // A record written before the field existed.
  std::string older = line;
  const std::string field = ",\"start_branch\":\"other\"";
  const std::string::size_type at = older.find(field);
  ASSERT_NE(at, std::string::npos) << older;
  older.erase(at, field.size());
  EXPECT_EQ(ParseTrialJson(older, "t", 1).result.start_branch, episode::StartBranch::kUnchecked);

  std::string unknown = line;
  unknown.replace(unknown.find("\"other\""), 7, "\"elbow\"");
  try {
    ParseTrialJson(unknown, "out/trials.jsonl", 2);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              "out/trials.jsonl: line 2: not a trial record: unknown start_branch \"elbow\"");
  }
}

TEST_F(SweepDirectoryTest, CsvRowsHaveTheHeaderColumnsAndQuoteText) {
  const std::string header = TrialCsvHeader();
  const std::string row = TrialCsvRow(ExampleRecord(2, "pvs"));
  auto columns = [](const std::string& line) {
    int count = 1;
    bool quoted = false;
    for (char c : line) {
      if (c == '"') quoted = !quoted;
      if (c == ',' && !quoted) ++count;
    }
    return count;
  };
  EXPECT_EQ(columns(header), columns(row));
  EXPECT_NE(row.find("\"the camera settled, \"\"quoted\"\", with a comma\""), std::string::npos)
      << row;
  EXPECT_NE(header.find("offset_t_norm_mm"), std::string::npos);
}

TEST_F(SweepDirectoryTest, ShardsSplitTrialsIntoContiguousBalancedBlocks) {
  int covered = 0;
  for (int index = 0; index < 3; ++index) {
    const auto [begin, end] = ShardTrials(10, index, 3);
    EXPECT_EQ(begin, covered);
    EXPECT_GE(end - begin, 3);
    EXPECT_LE(end - begin, 4);
    covered = end;
  }
  EXPECT_EQ(covered, 10);
  EXPECT_EQ(ShardTrials(2, 3, 5), std::make_pair(1, 1));  // more shards than trials: some are empty
  EXPECT_THROW(ShardTrials(10, 3, 3), InternalError);
}

TEST_F(SweepDirectoryTest, AppendedRecordsSurviveAndAResumeSeesThem) {
  const SweepManifest manifest = ExampleManifest();
  {
    SweepDirectory directory(Dir("run"), manifest);
    EXPECT_TRUE(directory.previous().empty());
    directory.Append(ExampleRecord(1, "lwt"));
    directory.Append(ExampleRecord(0, "pvs"));
  }
  EXPECT_TRUE(fs::exists(Dir("run/sweep.json")));
  EXPECT_EQ(ReadManifest(Dir("run")).controllers, manifest.controllers);
  SweepDirectory resumed(Dir("run"), manifest);
  ASSERT_EQ(resumed.previous().size(), 2u);
  const std::vector<TrialRecord> sorted = resumed.Records();
  EXPECT_EQ(sorted[0].draw.trial, 0);
  EXPECT_EQ(sorted[1].draw.trial, 1);
  const std::string csv = ReadText(Dir("run/trials.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);  // header and two rows
}

TEST_F(SweepDirectoryTest, ACutOffLastLineIsDroppedAndCutFromTheFile) {
  const SweepManifest manifest = ExampleManifest();
  {
    SweepDirectory directory(Dir("run"), manifest);
    directory.Append(ExampleRecord(0, "pvs"));
  }
  const std::string whole = ReadText(Dir("run/trials.jsonl"));
  const std::string partial = TrialJsonLine(ExampleRecord(1, "pvs")).substr(0, 40);
  std::ofstream(Dir("run/trials.jsonl"), std::ios::app)
      << partial;  // a kill in the middle of a write
  SweepDirectory resumed(Dir("run"), manifest);
  EXPECT_EQ(resumed.previous().size(), 1u);
  EXPECT_EQ(ReadText(Dir("run/trials.jsonl")), whole);
}

// Both files are read whole: beyond their caps (sparse files here) they are refused unread.
TEST_F(SweepDirectoryTest, AManifestOrTrialLogLargerThanAnySweepWritesIsRefusedUnread) {
  const SweepManifest manifest = ExampleManifest();
  { SweepDirectory directory(Dir("run"), manifest); }
  fs::resize_file(Dir("run/trials.jsonl"), (std::uintmax_t{16} << 30) + 1);
  try {
    SweepDirectory resumed(Dir("run"), manifest);
    ADD_FAILURE() << "a 16 GiB trials.jsonl was read";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              Dir("run/trials.jsonl") + ": is larger than 16384 MiB, more than any sweep writes");
  }
  fs::resize_file(Dir("run/sweep.json"), (std::uintmax_t{16} << 20) + 1);
  try {
    ReadManifest(Dir("run"));
    ADD_FAILURE() << "a 16 MiB sweep.json was read";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              Dir("run/sweep.json") + ": is larger than 16 MiB, more than any sweep writes");
  }
}

TEST_F(SweepDirectoryTest, RepeatedRecordWithOtherResultsIsAnError) {
  const std::string path = Dir("trials.jsonl");
  TrialRecord other = ExampleRecord(0, "pvs");
  other.result.outcome = episode::Outcome::kDiverged;
  std::ofstream(path) << TrialJsonLine(ExampleRecord(0, "pvs"))
                      << TrialJsonLine(ExampleRecord(0, "pvs")) << TrialJsonLine(other);
  try {
    ReadTrialRecords(path, false);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("line 3: trial 0 of controller \"pvs\" appears twice with different"),
              std::string::npos)
        << error.what();
  }
}

TEST_F(SweepDirectoryTest, AFolderOfAnotherSweepIsRefusedNamingTheFlag) {
  const SweepManifest manifest = ExampleManifest();
  { SweepDirectory directory(Dir("run"), manifest); }
  SweepManifest other = manifest;
  other.seed = 4;
  EXPECT_NE(
      OpenError(Dir("run"), other)
          .find("command line: --seed: " + Dir("run") + " holds the sweep with --seed 3, not 4"),
      std::string::npos)
      << OpenError(Dir("run"), other);
  other = manifest;
  other.trials = 11;
  EXPECT_NE(OpenError(Dir("run"), other).find("--trials: "), std::string::npos);
  other = manifest;
  other.shard_count = 2;
  EXPECT_NE(
      OpenError(Dir("run"), other).find("--shard: " + Dir("run") + " holds shard 0/1, not 0/2"),
      std::string::npos);
  other = manifest;
  other.spec_yaml = "seed: 1\nscene: /a/b.xml\nfeatures:\n  type: pvs\n";
  EXPECT_NE(OpenError(Dir("run"), other)
                .find("another spec (resolved spec line 4: '  type: lwt' vs '  type: pvs')"),
            std::string::npos)
      << OpenError(Dir("run"), other);
  EXPECT_EQ(OpenError(Dir("run"), manifest), "");
}

TEST_F(SweepDirectoryTest, ANonEmptyFolderThatIsNoSweepIsRefused) {
  fs::create_directories(Dir("busy"));
  std::ofstream(Dir("busy/notes.txt")) << "mine";
  EXPECT_NE(OpenError(Dir("busy"), ExampleManifest()).find("is not empty and holds no sweep.json"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(Dir("busy/notes.txt")));
  EXPECT_FALSE(fs::exists(Dir("busy/.lock")));  // refused before its lock is made
}

TEST_F(SweepDirectoryTest, ADiscardedNewSweepLeavesNothingAndAResumedOneIsKept) {
  {
    SweepDirectory directory(Dir("made/by/it"), ExampleManifest());
    directory.Append(ExampleRecord(0, "pvs"));
    directory.Discard();
  }
  EXPECT_FALSE(fs::exists(Dir("made")));
  fs::create_directories(Dir("empty"));
  {
    SweepDirectory directory(Dir("empty"), ExampleManifest());
    directory.Discard();
  }
  EXPECT_TRUE(fs::is_empty(Dir("empty")));
  { SweepDirectory directory(Dir("run"), ExampleManifest()); }
  {
    SweepDirectory resumed(Dir("run"), ExampleManifest());
    resumed.Discard();
  }
  EXPECT_TRUE(fs::exists(Dir("run/sweep.json")));
  EXPECT_TRUE(fs::exists(Dir("run/trials.csv")));
}

// RLIMIT_FSIZE fails a write past it with EFBIG (SIGXFSZ ignored), as a full disk fails it with
// ENOSPC: the manifest, written last and made the largest file here by a long controller name,
// does not fit. The folder must be left as the same command starts again.
TEST_F(SweepDirectoryTest, ADiskFullWhileTheManifestIsWrittenLeavesAFolderTheSameCommandStarts) {
  SweepManifest manifest = ExampleManifest();
  manifest.controllers.push_back(std::string(64 * 1024, 'x'));
  constexpr rlim_t kLimit = 16 * 1024;
  { SweepDirectory probe(Dir("probe"), ExampleManifest()); }
  ASSERT_LT(fs::file_size(Dir("probe/trials.csv")), kLimit);
  ASSERT_LT(fs::file_size(Dir("probe/spec.yaml")), kLimit);
  fs::create_directories(Dir("full"));
  const pid_t child = ::fork();
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit{};
    ::getrlimit(RLIMIT_FSIZE, &limit);
    const rlim_t hard = limit.rlim_max;
    limit.rlim_cur = kLimit;
    ::setrlimit(RLIMIT_FSIZE, &limit);
    const bool refused =
        !OpenError(Dir("full"), manifest).empty() && !OpenError(Dir("full/made"), manifest).empty();
    const bool left_nothing = fs::is_empty(Dir("full"));
    limit.rlim_cur = hard;
    ::setrlimit(RLIMIT_FSIZE, &limit);
    const bool starts_again = OpenError(Dir("full"), manifest).empty();
    ::_exit(refused ? (left_nothing ? (starts_again ? 0 : 3) : 2) : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0)
      << "1: not refused, 2: files left behind, 3: the same sweep then refused";
}

TEST_F(SweepDirectoryTest, AFolderInUseIsRefused) {
  SweepDirectory first(Dir("run"), ExampleManifest());
  EXPECT_NE(OpenError(Dir("run"), ExampleManifest()).find("in use by another pvsim sweep"),
            std::string::npos);
}

// A forked worker that outlives its sweep for a moment (both killed, the worker's SIGKILL still on
// its way) must not keep the folder locked against the rerun.
TEST_F(SweepDirectoryTest, AForkedWorkerThatClosesItsInheritedLockLeavesTheFolderFree) {
  for (bool close_in_worker : {true, false}) {
    const std::string dir = Dir(close_in_worker ? "closed" : "kept");
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    pid_t worker = -1;
    {
      SweepDirectory sweep(dir, ExampleManifest());
      worker = ::fork();
      ASSERT_GE(worker, 0);
      if (worker == 0) {
        if (close_in_worker) sweep.CloseInheritedLock();
        const char byte = 1;
        (void)!::write(ready[1], &byte, 1);
        ::sleep(30);  // killed by the test
        ::_exit(0);
      }
      char byte = 0;
      ASSERT_EQ(::read(ready[0], &byte, 1), 1);
    }  // the sweep's own process lets go of the folder
    const std::string error = OpenError(dir, ExampleManifest());
    ::kill(worker, SIGKILL);
    ::waitpid(worker, nullptr, 0);
    ::close(ready[0]);
    ::close(ready[1]);
    if (close_in_worker) {
      EXPECT_EQ(error, "") << "the rerun may open the folder while the worker still lives";
    } else {
      EXPECT_NE(error.find("in use by another pvsim sweep"), std::string::npos)
          << "a worker's inherited handle holds the lock: " << error;
    }
  }
}

TEST_F(SweepDirectoryTest, AResumeRefusesLogsThatAreSymbolicLinksAndLeavesTheirTargetsAlone) {
  const SweepManifest manifest = ExampleManifest();
  for (const char* name : {"trials.jsonl", "trials.csv", ".lock"}) {
    const std::string dir = Dir(std::string("run") + name);
    {
      SweepDirectory directory(dir, manifest);
      directory.Append(ExampleRecord(0, "pvs"));
    }
    // The user's file, with an unfinished last line that a resume would cut from trials.jsonl.
    const std::string outside = Dir(std::string("outside") + name);
    const std::string precious = "the user's data, no newline at the end";
    std::ofstream(outside) << precious;
    const std::string log = dir + "/" + name;
    fs::remove(log);
    fs::create_symlink(outside, log);
    const std::string error = OpenError(dir, manifest);
    EXPECT_NE(error.find(log + ": is a symbolic link"), std::string::npos) << name << ": " << error;
    EXPECT_EQ(ReadText(outside), precious) << name;
    EXPECT_TRUE(fs::is_symlink(log)) << name;
  }
}

TEST_F(SweepDirectoryTest, MergeCountsTrialsTimesControllersWithoutOverflow) {
  SweepManifest manifest = ExampleManifest();
  manifest.trials = (1 << 30) + 1;  // × 4 controllers is 2^32 + 4, which wraps to 4 in an int
  manifest.controllers = {"a", "b", "c", "d"};
  {
    SweepDirectory shard(Dir("shard"), manifest);
    for (const std::string& controller : manifest.controllers) {
      shard.Append(ExampleRecord(0, controller));
    }
  }
  const MergeReport report = MergeSweeps({Dir("shard")}, Dir("merged"));
  EXPECT_EQ(report.records, 4);
  EXPECT_FALSE(report.complete);
}

// A count the manifest cannot hold exactly is refused by name: nlohmann's get<int>() read 2^32 + 1
// trials as 1 (a complete sweep of one trial), 2.5 as 2, and 1e300 was undefined behaviour.
TEST_F(SweepDirectoryTest, ACountThatIsNoExactIntIsRefusedNotWrappedOrTruncated) {
  { SweepDirectory folder(Dir("sweep"), ExampleManifest()); }
  const std::string path = Dir("sweep") + "/sweep.json";
  std::stringstream text;
  text << std::ifstream(path).rdbuf();
  const std::string original = text.str();
  const std::size_t at = original.find("\"trials\":");
  ASSERT_NE(at, std::string::npos) << original;
  const std::size_t end = original.find_first_of(",}", at);
  for (const char* count : {"4294967297", "2147483648", "2.5", "1e300", "-1e300", "\"3\""}) {
    std::ofstream(path) << original.substr(0, at) << "\"trials\": " << count
                        << original.substr(end);
    try {
      const SweepManifest manifest = ReadManifest(Dir("sweep"));
      ADD_FAILURE() << count << " read as " << manifest.trials << " trials";
    } catch (const InputError& error) {
      EXPECT_EQ(error.file(), path);
      EXPECT_EQ(error.field(), "trials") << error.what();
    }
  }
  TrialRecord record = ExampleRecord(3, "pvs");
  std::string line = TrialJsonLine(record);
  const std::size_t iterations = line.find("\"iterations\":");
  ASSERT_NE(iterations, std::string::npos);
  line.replace(iterations, line.find(',', iterations) - iterations, "\"iterations\":4294967338");
  try {
    ParseTrialJson(line, "out/trials.jsonl", 2);
    ADD_FAILURE() << "4294967338 iterations read as an int";
  } catch (const InputError& error) {
    EXPECT_EQ(error.field(), "line 2, iterations") << error.what();
  }
}

// A record of a controller the manifest does not name was merged and then failed an internal check
// while the results were summarised (found by fuzzing); it is the shard's error.
TEST_F(SweepDirectoryTest, MergeRefusesARecordOfAnUnknownController) {
  const SweepManifest manifest = ExampleManifest();
  {
    SweepDirectory shard(Dir("shard"), manifest);
    shard.Append(ExampleRecord(0, "not-a-controller"));
  }
  try {
    MergeSweeps({Dir("shard")}, Dir("merged"));
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file(), Dir("shard") + "/trials.jsonl");
    EXPECT_EQ(error.field(), "trial 0");
    EXPECT_EQ(
        error.problem().rfind("controller \"not-a-controller\" is not one of the sweep's [", 0), 0u)
        << error.what();
  }
  EXPECT_FALSE(std::filesystem::exists(Dir("merged") + "/results.json"));
}

// A record whose level its trial does not have (level 4 of a 2-level sweep) was merged and then
// failed an internal check while the results were summarised (found by fuzzing).
TEST_F(SweepDirectoryTest, MergeAndResumeRefuseARecordAtAnotherLevelThanItsTrial) {
  const SweepManifest manifest = ExampleManifest();
  {
    SweepDirectory shard(Dir("shard"), manifest);
    TrialRecord record = ExampleRecord(3, "pvs");
    record.draw.level = 4;
    shard.Append(record);
  }
  const std::string expected = "level 4, but the trial is at level 1 of the sweep's 2";
  try {
    MergeSweeps({Dir("shard")}, Dir("merged"));
    ADD_FAILURE() << "merge: no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file(), Dir("shard") + "/trials.jsonl");
    EXPECT_EQ(error.field(), "trial 3");
    EXPECT_EQ(error.problem(), expected);
  }
  EXPECT_FALSE(std::filesystem::exists(Dir("merged") + "/results.json"));
  try {
    SweepDirectory resumed(Dir("shard"), manifest);
    ADD_FAILURE() << "resume: no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.field(), "trial 3");
    EXPECT_EQ(error.problem(), expected);
  }
}

}  // namespace
}  // namespace pvsim::sweeps
