// `pvsim sweep` and `pvsim merge` as a user meets them: bad input exits 2 with one line naming the
// flag, a sweep killed mid-way (SIGKILL, then SIGTERM) resumes to the unkilled results, and the GNU
// parallel script's shards merge to the unsharded sweep.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/command_runner.h"
#include "sweeps/sweep_directory.h"
#include "sweeps/sweep_record.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;
using testing::CommandOutput;
using testing::PvsimBinary;
using testing::RunCommand;

const char* const kSpec = "scenes/sweeps/convergence.yaml";
const char* const kSets = "--set stop.max_iterations=6";

std::string SweepCommand(const std::string& out, int trials = 4, const std::string& extra = "",
                         int seed = 5) {
  return PvsimBinary() + " sweep " + kSpec + " --trials " + std::to_string(trials) + " --seed " +
         std::to_string(seed) + " " + kSets + " --out '" + out + "' " + extra;
}

int CountLines(const std::string& path) {
  std::ifstream in(path);
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  return lines;
}

// Starts pvsim with `arguments` (no shell, so the pid is pvsim's), output to /dev/null.
pid_t StartPvsim(const std::vector<std::string>& arguments) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string binary = PvsimBinary();
    argv.push_back(binary.data());
    std::vector<std::string> copies = arguments;
    for (std::string& argument : copies) argv.push_back(argument.data());
    argv.push_back(nullptr);
    if (::chdir(PVSIM_SOURCE_DIR) != 0) ::_exit(127);
    ::freopen("/dev/null", "w", stdout);
    ::freopen("/dev/null", "w", stderr);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits until `path` has at least `lines` lines or the process ends; true when it has them.
bool WaitForLines(const std::string& path, int lines, pid_t pid) {
  for (int i = 0; i < 6000; ++i) {
    if (CountLines(path) >= lines) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

void ExpectSameRecords(const std::string& expected_path, const std::string& actual_path) {
  const std::vector<sweeps::TrialRecord> expected = sweeps::ReadTrialRecords(expected_path, false);
  std::vector<sweeps::TrialRecord> actual = sweeps::ReadTrialRecords(actual_path, false);
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_TRUE(sweeps::SameResult(expected[i], actual[i]))
        << "record " << i << ": trial " << actual[i].draw.trial << " " << actual[i].controller;
  }
}

class SweepCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new testing::TemporaryFolder("sweep_cli_test");
    reference_ = new CommandOutput(RunCommand(SweepCommand(*folder_ / "reference")));
  }
  static void TearDownTestSuite() {
    delete reference_;
    delete folder_;
  }

  static std::string Dir(const std::string& name) { return *folder_ / name; }

  static testing::TemporaryFolder* folder_;
  static CommandOutput* reference_;
};

testing::TemporaryFolder* SweepCliTest::folder_ = nullptr;
CommandOutput* SweepCliTest::reference_ = nullptr;

TEST_F(SweepCliTest, ACompleteSweepExitsZeroAndPrintsTheTable) {
  EXPECT_EQ(reference_->exit_code, 0) << reference_->err;
  EXPECT_NE(reference_->out.find("12 ran now, 0 from earlier runs, 12 of 12 recorded"),
            std::string::npos)
      << reference_->out;
  EXPECT_NE(reference_->out.find("| pvs | all |"), std::string::npos) << reference_->out;
  EXPECT_NE(reference_->out.find("| lwt | all |"), std::string::npos) << reference_->out;
  // Not a terminal: a plain progress line, at least the last one.
  EXPECT_NE(reference_->err.find("pvsim sweep: 12/12 episodes"), std::string::npos)
      << reference_->err;
  EXPECT_EQ(CountLines(Dir("reference") + "/trials.jsonl"), 12);
  EXPECT_EQ(CountLines(Dir("reference") + "/trials.csv"), 13);
}

TEST_F(SweepCliTest, BadInputExitsTwoWithOneLineNamingTheFlag) {
  struct Case {
    std::string command;
    std::string message;
  };
  const std::vector<Case> cases = {
      {SweepCommand(Dir("bad"), 0), "pvsim: command line: --trials: must be in [1, 1000000], got 0\n"},
      {SweepCommand(Dir("bad"), 4, "--shard 3/3"),
       "pvsim: command line: --shard: index out of range: 3/3 (expected i/n with 0 ≤ i < n)\n"},
      {SweepCommand(Dir("bad"), 4, "--shard 1of3"),
       "pvsim: command line: --shard: expected i/n with 0 ≤ i < n (e.g. 0/4), got '1of3'\n"},
      {SweepCommand(Dir("bad"), 4, "--jobs 0"),
       "pvsim: command line: --jobs: must be in [1, 1024], got 0\n"},
      {SweepCommand(Dir("reference"), 4, "", 6),
       "pvsim: command line: --seed: " + Dir("reference") +
           " holds the sweep with --seed 5, not 6; resume with the same arguments or use another "
           "--out\n"},
      {PvsimBinary() + " merge '" + Dir("nothing") + "' --out '" + Dir("bad") + "'",
       "pvsim: " + Dir("nothing") + "/sweep.json: missing: " + Dir("nothing") +
           " is not a pvsim sweep folder\n"},
  };
  for (const Case& c : cases) {
    const CommandOutput output = RunCommand(c.command);
    EXPECT_EQ(output.exit_code, 2) << c.command;
    EXPECT_EQ(output.err, c.message) << c.command;
  }
  EXPECT_FALSE(fs::exists(Dir("bad")));
}

// Each whole-number flag is read on its 64-bit value before it is narrowed: CLI11 took --seed
// 99999999999999999999, --trials 0x10 and ' 3', and --trials 2147483647 ended in std::bad_alloc
// after it had written the sweep folder.
TEST_F(SweepCliTest, WholeNumberFlagsAreRangeCheckedOnTheir64BitValueAndLeaveNothing) {
  const auto command = [this](const std::string& trials, const std::string& seed,
                              const std::string& extra) {
    return PvsimBinary() + " sweep " + kSpec + " --trials '" + trials + "' --seed '" + seed +
           "' " + kSets + " --out '" + Dir("bad") + "' " + extra;
  };
  struct Case {
    std::string command;
    std::string message;
  };
  const std::string whole_trials = "--trials: expected a whole number in [1, 1000000], got ";
  const std::vector<Case> cases = {
      {command("2147483647", "5", ""), "--trials: must be in [1, 1000000], got 2147483647"},
      {command("4294967297", "5", ""), "--trials: must be in [1, 1000000], got 4294967297"},
      {command("1000001", "5", ""), "--trials: must be in [1, 1000000], got 1000001"},
      {command("0x10", "5", ""), whole_trials + "'0x10'"},
      {command(" 3", "5", ""), whole_trials + "' 3'"},
      {command("1e3", "5", ""), whole_trials + "'1e3'"},
      {command("4", "99999999999999999999", ""),
       "--seed: must be in [0, 9223372036854775807], got 99999999999999999999"},
      {command("4", "-1", ""), "--seed: must be in [0, 9223372036854775807], got -1"},
      {command("4", "5", "--jobs 4294967298"), "--jobs: must be in [1, 1024], got 4294967298"},
      {command("4", "5", "--limit 4294967297"),
       "--limit: must be in [0, 2147483647], got 4294967297"},
      {command("4", "5", "--limit -1"), "--limit: must be in [0, 2147483647], got -1"},
  };
  for (const Case& c : cases) {
    const CommandOutput output = RunCommand(c.command);
    EXPECT_EQ(output.exit_code, 2) << c.command;
    EXPECT_EQ(output.err, "pvsim: command line: " + c.message + "\n") << c.command;
    EXPECT_FALSE(fs::exists(Dir("bad"))) << c.command;
  }
}

// A key that only the episodes refuse (the target out of the camera's reach) is refused before
// any record, and leaves no folder: the corrected command then starts, not "the spec differs".
TEST_F(SweepCliTest, ASweepRefusedForABadValueLeavesNothingAndTheCorrectedCommandRuns) {
  const CommandOutput refused =
      RunCommand(SweepCommand(Dir("bad-value"), 1, "--set target.depth=1e9"));
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_EQ(testing::LineCount(refused.err), 1) << refused.err;
  EXPECT_FALSE(fs::exists(Dir("bad-value")));
  const CommandOutput corrected = RunCommand(SweepCommand(Dir("bad-value"), 1, "--limit 1"));
  EXPECT_EQ(corrected.exit_code, 1) << corrected.err;  // one of its two episodes: incomplete
  EXPECT_EQ(CountLines(Dir("bad-value") + "/trials.jsonl"), 1);
}

TEST_F(SweepCliTest, MergingShardsOfDifferentSpecsExitsTwo) {
  const CommandOutput a =
      RunCommand(SweepCommand(Dir("spec-a"), 4, "--shard 0/2 --limit 1 --quiet"));
  const CommandOutput b = RunCommand(
      SweepCommand(Dir("spec-b"), 4, "--shard 1/2 --limit 1 --quiet --set control.lambda=20"));
  EXPECT_EQ(a.exit_code, 1) << a.err;  // stopped by --limit: incomplete
  EXPECT_EQ(b.exit_code, 1) << b.err;
  const CommandOutput merge = RunCommand(PvsimBinary() + " merge '" + Dir("spec-a") + "' '" +
                                         Dir("spec-b") + "' --out '" + Dir("ab") + "'");
  EXPECT_EQ(merge.exit_code, 2);
  EXPECT_EQ(
      merge.err.rfind("pvsim: " + Dir("spec-b") + "/sweep.json: spec_yaml: a different spec than " +
                          Dir("spec-a") + " (resolved spec line ",
                      0),
      0u)
      << merge.err;
  EXPECT_NE(merge.err.find("lambda"), std::string::npos) << merge.err;
  EXPECT_EQ(std::count(merge.err.begin(), merge.err.end(), '\n'), 1);
  EXPECT_FALSE(fs::exists(Dir("ab")));
}

TEST_F(SweepCliTest, AKilledSweepResumesToTheSameResults) {
  const std::string out = Dir("killed");
  const std::vector<std::string> arguments = {"sweep",  kSpec, "--trials", "4",
                                              "--seed", "5",   "--set",    "stop.max_iterations=6",
                                              "--out",  out};
  // SIGKILL: no chance to clean up; only whole lines may remain.
  pid_t pid = StartPvsim(arguments);
  ASSERT_TRUE(WaitForLines(out + "/trials.jsonl", 1, pid));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const int after_kill =
      static_cast<int>(sweeps::ReadTrialRecords(out + "/trials.jsonl", false).size());
  EXPECT_GE(after_kill, 1);
  EXPECT_LT(after_kill, 12);

  // SIGTERM (Slurm's time limit): the running episodes stop, the finished ones stay, exit 1.
  pid = StartPvsim(arguments);
  ASSERT_TRUE(WaitForLines(out + "/trials.jsonl", after_kill + 1, pid));
  ::kill(pid, SIGTERM);
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    ADD_FAILURE() << "the sweep finished before SIGTERM arrived";
  } else {
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << "status " << status;
  }

  const CommandOutput rerun = RunCommand(SweepCommand(out));
  EXPECT_EQ(rerun.exit_code, 0) << rerun.err;
  // 4 trials under the spec's 3 controllers.
  EXPECT_NE(rerun.out.find(" from earlier runs, 12 of 12 recorded"), std::string::npos)
      << rerun.out;
  ExpectSameRecords(Dir("reference") + "/trials.jsonl", out + "/trials.jsonl");
  EXPECT_EQ(CountLines(out + "/trials.csv"), 13);
}

TEST_F(SweepCliTest, ATrialRepeatsExactlyWithPvsimRunAndItsSetLines) {
  const std::vector<sweeps::TrialRecord> records =
      sweeps::ReadTrialRecords(Dir("reference") + "/trials.jsonl", false);
  ASSERT_GE(records.size(), 4u);
  const sweeps::TrialRecord& record = records[3];  // trial 1, the second controller
  ASSERT_FALSE(record.run_sets.empty());
  std::string command =
      PvsimBinary() + " run " + kSpec + " " + kSets + " --quiet --out '" + Dir("repeat") + "'";
  for (const std::string& set : record.run_sets) command += " --set '" + set + "'";
  const CommandOutput output = RunCommand(command);
  ASSERT_NE(output.exit_code, 2) << output.err;
  const nlohmann::json summary =
      nlohmann::json::parse(testing::ReadFileText(Dir("repeat") + "/summary.json"));
  EXPECT_EQ(summary["outcome"], record.outcome());
  EXPECT_EQ(summary["iterations"], record.result.iterations);
  EXPECT_EQ(summary["final_error"]["translation_norm_mm"].get<double>(),
            record.result.final_error.translation_norm_mm);
  EXPECT_EQ(summary["final_error"]["rotation_norm_deg"].get<double>(),
            record.result.final_error.rotation_norm_deg);
}

TEST_F(SweepCliTest, ParallelScriptShardsMergeToTheUnshardedSweep) {
  const std::string out = Dir("parallel");
  const CommandOutput output =
      RunCommand("tools/run_sweep_parallel.sh -q -j 2 -p " + PvsimBinary() + " " + kSpec +
                 " 4 5 3 '" + out + "' -- " + kSets);
  EXPECT_EQ(output.exit_code, 0) << output.err;
  for (int shard = 0; shard < 3; ++shard) {
    const sweeps::SweepManifest manifest =
        sweeps::ReadManifest(out + "/shards/" + std::to_string(shard));
    EXPECT_EQ(manifest.shard_index, shard);
    EXPECT_EQ(manifest.shard_count, 3);
  }
  ExpectSameRecords(Dir("reference") + "/trials.jsonl", out + "/merged/trials.jsonl");
  EXPECT_EQ(sweeps::ReadManifest(out + "/merged").shard_count, 1);
  // Rerunning resumes: nothing left to run, the merge is redone, still complete.
  const CommandOutput again = RunCommand("tools/run_sweep_parallel.sh -q -p " + PvsimBinary() +
                                         " " + kSpec + " 4 5 3 '" + out + "' -- " + kSets);
  EXPECT_EQ(again.exit_code, 0) << again.err;
  // Bad input inside a shard is bad input of the script.
  const CommandOutput bad = RunCommand("tools/run_sweep_parallel.sh -q -p " + PvsimBinary() + " " +
                                       kSpec + " 0 5 2 '" + Dir("parallel-bad") + "'");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--trials: must be in [1, 1000000], got 0"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace pvsim::cli
