// `pvsim run` as a user meets it: malformed specs and options exit 2 with one line naming the file
// and field and leave no run directory; a --out that is not an earlier run is refused, untouched; a
// failing episode exits 1 with a complete run directory.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "cli/command_runner.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;
using testing::CommandOutput;
using testing::PvsimBinary;
using testing::ReadFileText;
using testing::RunCommand;
using testing::TemporaryFolder;

CommandOutput RunPvsim(const std::string& arguments) {
  return RunCommand(PvsimBinary() + " " + arguments);
}

class RunCommandTest : public ::testing::Test {
 protected:
  std::string WriteSpec(const std::string& name, const std::string& text) {
    const std::string path = scratch_ / name;
    std::ofstream(path) << text;
    return path;
  }

  TemporaryFolder scratch_{"run_command_test"};
};

struct MalformedCase {
  const char* what;
  std::string spec_text;  // empty: no spec file (the embedded default)
  std::string sets;       // --set arguments
  std::string expected;   // substring of the one error line: the field and the problem
};

TEST_F(RunCommandTest, MalformedSpecsExitTwoNamingTheFieldAndLeaveNoRunDirectory) {
  const std::vector<MalformedCase> cases = {
      {"unknown key", "contol:\n  lambda: 3\n", "",
       "contol.lambda: unknown key (did you mean control.lambda?)"},
      {"wrong type", "control:\n  lambda: fast\n", "", "control.lambda:"},
      {"negative gain", "control:\n  lambda: -3\n", "", "control.lambda: must be > 0"},
      {"bad enum", "features:\n  type: dct\n", "", "features.type:"},
      {"list of wrong length", "start:\n  translation: [0.01, 0.02]\n", "", "start.translation:"},
      {"missing texture", "target:\n  texture: textures/none.png\n", "", "target.texture:"},
      {"missing scene", "scene: scenes/none.xml\n", "", "scene:"},
      {"unknown camera", "camera:\n  name: nope\n", "", "camera.name: no camera 'nope'"},
      {"image larger than the buffer", "camera:\n  width: 640\n  height: 480\n", "",
       "camera.width: 640×480 exceeds the off-screen buffer"},
      {"image larger than the buffer by --set", "",
       "--set camera.width=640 --set camera.height=480",
       "--set: camera.width: 640×480 exceeds the off-screen buffer"},
      {"unreachable start", "start:\n  frame: camera\n  translation: [0, 0, -1.5]\n", "",
       "start.translation: start pose unreachable"},
      {"start reached only in another posture than I*'s (trial 14 of the texture benchmark)",
       "start:\n  frame: object\n  rotation: thetau\n"
       "  translation: [-0.03880021172, -0.05581621316, -0.01711388076]\n"
       "  rotation_deg: [-4.226919257, 31.44674338, -18.0260789]\n",
       "", "start.translation: start pose reached only in another posture than I*'s"},
      {"arm's base moved out of reach", "", "--set arm_base.translation=[5,0,0]",
       "--set: arm_base: the arm with its base moved by [5, 0, 0] m and turned by [0, 0, 0] deg "
       "does not reach the desired pose"},
      {"levels out of range", "features:\n  levels: 9\n", "", "features.levels:"},
      {"subband of a missing level", "features:\n  levels: 2\n  subbands: [A3]\n", "",
       "features.subbands:"},
      {"ramp ending before it starts",
       "lighting:\n  changes:\n    - {light: key, field: diffuse, kind: ramp, start: 2, end: 1, "
       "from: [1, 1, 1], "
       "to: [2, 2, 2]}\n",
       "", "lighting.changes[0]"},
      {"negative colour",
       "lighting:\n  changes:\n    - {light: key, field: diffuse, kind: step, start: 0, value: "
       "[-1, 0, 0]}\n",
       "", "lighting.changes[0]"},
      {"unknown light",
       "lighting:\n  changes:\n    - {light: sun, field: diffuse, kind: step, start: 0, value: [1, "
       "1, 1]}\n",
       "", "no light 'sun'"},
      {"YAML syntax error", "control: [1, 2\n", "", "line"},
      {"--set without =", "", "--set control.lambda", "--set: control.lambda: expected key=value"},
      {"--set unknown key", "", "--set control.lamda=3",
       "control.lamda: unknown key (did you mean control.lambda?)"},
      {"zero iterations", "stop:\n  max_iterations: 0\n", "", "stop.max_iterations:"},
  };
  for (const MalformedCase& malformed : cases) {
    const fs::path out = scratch_ / "run";
    std::string arguments = "run ";
    if (!malformed.spec_text.empty()) arguments += WriteSpec("bad.yaml", malformed.spec_text) + " ";
    arguments += malformed.sets + " --out " + out.string() + " --quiet";
    const CommandOutput result = RunPvsim(arguments);
    EXPECT_EQ(result.exit_code, 2) << malformed.what << "\n" << result.err << result.out;
    const std::string& errors = result.err;
    EXPECT_EQ(std::count(errors.begin(), errors.end(), '\n'), 1)
        << malformed.what << ": " << errors;
    EXPECT_NE(errors.find(malformed.expected), std::string::npos)
        << malformed.what << ": " << errors;
    if (!malformed.spec_text.empty()) {
      EXPECT_NE(errors.find("bad.yaml"), std::string::npos) << malformed.what << ": " << errors;
    }
    EXPECT_FALSE(fs::exists(out)) << malformed.what;
    for (const fs::directory_entry& entry : fs::directory_iterator(scratch_.path())) {
      EXPECT_EQ(entry.path().filename().string().find(".run.partial"), std::string::npos)
          << malformed.what;
    }
  }
}

// One line on stderr that names `path`, exit 2: the refusal of a --out that pvsim must not touch.
void ExpectRefusalNaming(const CommandOutput& result, const std::string& path,
                         const std::string& problem) {
  EXPECT_EQ(result.exit_code, 2) << result.err << result.out;
  EXPECT_EQ(testing::LineCount(result.err), 1) << result.err;
  EXPECT_NE(result.err.find(path), std::string::npos) << result.err;
  EXPECT_NE(result.err.find(problem), std::string::npos) << result.err;
}

// The entries of `dir` whose names start with `prefix`.
std::vector<std::string> EntriesStartingWith(const fs::path& dir, const std::string& prefix) {
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0) names.push_back(name);
  }
  return names;
}

TEST_F(RunCommandTest, OutThatIsNotAnEarlierRunIsRefusedAndLeftAsItWas) {
  const std::string quick = "run --set stop.max_iterations=1 --quiet --out ";
  const std::string file = WriteSpec("notes.txt", "the user's notes\n");
  ExpectRefusalNaming(RunPvsim(quick + file), file, "is a file");
  EXPECT_EQ(ReadFileText(file), "the user's notes\n");

  const fs::path folder = scratch_ / "thesis";
  fs::create_directories(folder / "chapter1");
  std::ofstream(folder / "chapter1" / "draft.tex") << "text";
  ExpectRefusalNaming(RunPvsim(quick + folder.string()), folder.string(), "chapter1");
  EXPECT_EQ(ReadFileText(folder / "chapter1" / "draft.tex"), "text");

  // A run the user added a file to is theirs too now.
  const fs::path run = scratch_ / "run";
  ASSERT_EQ(RunPvsim(quick + run.string()).exit_code, 1);
  std::ofstream(run / "notes.md") << "why this run matters";
  ExpectRefusalNaming(RunPvsim(quick + run.string()), run.string(), "notes.md");
  EXPECT_EQ(ReadFileText(run / "notes.md"), "why this run matters");

  const fs::path link = scratch_ / "link";
  fs::create_directory_symlink(folder, link);
  ExpectRefusalNaming(RunPvsim(quick + link.string()), link.string(), "symbolic link");
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_TRUE(EntriesStartingWith(scratch_.path(), ".").empty());
}

TEST_F(RunCommandTest, EarlierRunWithItsVideoAndPlotsIsReplaced) {
  const fs::path run = scratch_ / "run";
  const std::string quick = "run --set stop.max_iterations=1 --quiet --out " + run.string();
  ASSERT_EQ(RunPvsim(quick).exit_code, 1);
  std::ofstream(run / "velocity.png") << "plot";
  std::ofstream(run / "video.mp4") << "video";
  const CommandOutput again = RunPvsim(quick);
  EXPECT_EQ(again.exit_code, 1) << again.err;
  EXPECT_TRUE(fs::exists(run / "summary.json"));
  EXPECT_FALSE(fs::exists(run / "velocity.png"));
  EXPECT_TRUE(EntriesStartingWith(scratch_.path(), ".").empty());
}

// The arm's start posture is checked where the arm carries the camera (docs/arms.md).
TEST_F(RunCommandTest, TheSummaryRecordsTheStartBranchInTheArmModesOnly) {
  for (const auto& [mode, expected] : std::vector<std::pair<std::string, std::string>>{
           {"dynamic", "\"start_branch\": \"desired\""},
           {"kinematic", "\"start_branch\": \"desired\""},
           {"camera", "\"start_branch\": null"}}) {
    const fs::path run = scratch_ / mode;
    const CommandOutput result =
        RunPvsim("run --set stop.max_iterations=1 --set motion.mode=" + mode + " --quiet --out " +
                 run.string());
    EXPECT_EQ(result.exit_code, 1) << result.err;
    const std::string summary = ReadFileText(run / "summary.json");
    EXPECT_NE(summary.find(expected), std::string::npos) << mode << summary;
  }
}

// `pvsim info` exits 2 on a start the arm's modes refuse (docs/arms.md#the-start-posture), as run
// does, and 0 on it in camera mode, which runs it.
TEST_F(RunCommandTest, InfoExitsTwoWhereRunRefusesAStartInAnotherPosture) {
  const std::string trial14 =
      " --set start.frame=object --set start.rotation=thetau"
      " --set 'start.translation=[-0.03880021172, -0.05581621316, -0.01711388076]'"
      " --set 'start.rotation_deg=[-4.226919257, 31.44674338, -18.0260789]'";
  const CommandOutput dynamic = RunPvsim("info" + trial14);
  EXPECT_EQ(dynamic.exit_code, 2) << dynamic.err;
  EXPECT_NE(dynamic.out.find("run and sweep refuse it"), std::string::npos) << dynamic.out;
  const CommandOutput camera = RunPvsim("info" + trial14 + " --set motion.mode=camera");
  EXPECT_EQ(camera.exit_code, 0) << camera.err;
  EXPECT_NE(camera.out.find("does not reach the start"), std::string::npos) << camera.out;
  EXPECT_EQ(camera.out.find("refuse"), std::string::npos) << camera.out;
}

TEST_F(RunCommandTest, SecondRunOnTheSameOutIsRefusedWhileTheFirstHoldsIt) {
  const fs::path run = scratch_ / "run";
  // What a run in progress holds (see RunDirectory): the lock beside its --out.
  const std::string lock_path = (scratch_.path() / ".run.lock").string();
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  const CommandOutput result =
      RunPvsim("run --set stop.max_iterations=1 --quiet --out " + run.string());
  ::close(fd);
  ExpectRefusalNaming(result, run.string(), "in use by another pvsim run");
  EXPECT_FALSE(fs::exists(run));
}

TEST_F(RunCommandTest, StagingFoldersOfDeadRunsAreRemovedThoseOfLiveOnesKept) {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);  // a process id that is no longer alive
  const std::string dead = ".run.partial-" + std::to_string(child);
  const std::string live = ".run.partial-" + std::to_string(::getpid());
  fs::create_directories(scratch_.path() / dead / "sub");
  fs::create_directories(scratch_.path() / (dead + ".old"));
  fs::create_directories(scratch_.path() / live);
  const std::string other = ".other.partial-" + std::to_string(child);
  fs::create_directories(scratch_.path() / other);
  const fs::path run = scratch_ / "run";
  EXPECT_EQ(RunPvsim("run --set stop.max_iterations=1 --quiet --out " + run.string()).exit_code, 1);
  EXPECT_FALSE(fs::exists(scratch_.path() / dead));
  EXPECT_FALSE(fs::exists(scratch_.path() / (dead + ".old")));
  EXPECT_TRUE(fs::exists(scratch_.path() / live));
  EXPECT_TRUE(fs::exists(scratch_.path() / other));
}

TEST_F(RunCommandTest, SpecThatIsADeviceAFifoOrHugeIsRefusedWithoutReadingIt) {
  const std::string fifo = scratch_ / "spec.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const std::string huge = scratch_ / "huge.yaml";
  {
    std::ofstream out(huge);
    const std::string comment(1023, '#');
    for (int i = 0; i < 1024 + 1; ++i) out << comment << '\n';
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"/dev/zero", "is not a regular file"},
      {fifo, "is not a regular file"},
      {huge, "is larger than 1 MiB"},
  };
  for (const auto& [spec, problem] : cases) {
    // Before the bound, /dev/zero read without end and the FIFO blocked: `timeout` keeps a hang a
    // failure.
    const CommandOutput result = RunCommand("timeout 20 " + PvsimBinary() + " run " + spec +
                                            " --quiet --out " + (scratch_ / "run"));
    ExpectRefusalNaming(result, spec, problem);
  }
  EXPECT_FALSE(fs::exists(scratch_ / "run"));
}

TEST_F(RunCommandTest, InterruptOrTerminateEndsARunAsInterruptedNotPassed) {
  // Criteria every pose meets and stop rules that never fire: only the signal ends the episode.
  const std::string endless =
      " run --quiet --set motion.mode=camera --set stop.max_iterations=1000000"
      " --set stop.error_threshold=0 --set stop.min_step_mm=0 --set stop.min_step_deg=0"
      " --set stop.stagnation_window=1000000 --set stop.stall_window=1000000"
      " --set pass.translation_mm=1e6 --set pass.rotation_deg=1e3 --out ";
  for (const char* signal : {"INT", "TERM"}) {
    const fs::path out = scratch_ / (std::string("run_") + signal);
    const CommandOutput result =
        RunCommand(PvsimBinary() + endless + out.string() + " & pid=$!; sleep 4; kill -" + signal +
                   " $pid; wait $pid; echo $?");
    EXPECT_EQ(result.out, "1\n") << signal << ": " << result.err;
    const std::string summary = ReadFileText(out / "summary.json");
    EXPECT_NE(summary.find("\"outcome\": \"interrupted\""), std::string::npos) << signal;
    EXPECT_NE(summary.find("\"passed\": false"), std::string::npos) << signal << summary;
  }
}

TEST_F(RunCommandTest, SceneWithANanIsRefusedAndMujocoWritesNoLogHere) {
  const std::string scene = WriteSpec(
      "nan.xml", "<mujoco>\n  <option gravity=\"0 0 nan\"/>\n  <worldbody/>\n</mujoco>\n");
  const fs::path cwd = scratch_.path() / "cwd";
  fs::create_directories(cwd);
  const CommandOutput result = RunCommand("cd '" + cwd.string() + "' && " + PvsimBinary() +
                                          " run --quiet --set scene=" + scene + " --out run");
  ExpectRefusalNaming(result, scene, "NaN");
  EXPECT_EQ(result.out, "");
  EXPECT_TRUE(fs::is_empty(cwd)) << "MuJoCo wrote into the working directory";
}

// With a 16×240 image, video.width=7680 asked for 3840×57600 px outside panels: 2.7 GB were
// allocated before MuJoCo's "Offscreen framebuffer is not complete". The widest video the refusal
// names is one that runs.
TEST_F(RunCommandTest, AVideoFrameTallerThanItsCapIsRefusedNamingTheWidestThatFits) {
  const fs::path out = scratch_ / "video";
  const std::string image = " --quiet --set camera.width=16 --set features.border=3";
  const CommandOutput refused =
      RunPvsim("run" + image + " --set video.width=7680 --video --out " + out.string());
  ExpectRefusalNaming(refused, "--set: video.width: 7680 makes a 7680×135360 px video frame",
                      "for the 16×240 px camera image, taller than 7680 px (at most "
                      "video.width=434 for this image)");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(fs::is_empty(scratch_.path()));
  const CommandOutput widest = RunPvsim("run" + image +
                                        " --set video.width=434 --set stop.max_iterations=1 "
                                        "--video --out " + out.string());
  EXPECT_EQ(widest.exit_code, 1) << widest.err;
  EXPECT_TRUE(fs::exists(out / "video.mp4"));
}

TEST_F(RunCommandTest, FailedEpisodeExitsOneWithACompleteRunDirectory) {
  const fs::path out = scratch_ / "failed";
  const CommandOutput result =
      RunPvsim("run --set stop.max_iterations=3 --out " + out.string() + " --quiet");
  EXPECT_EQ(result.exit_code, 1) << result.err;
  for (const char* file : {"spec.yaml", "log.csv", "summary.json"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  std::ifstream summary(out / "summary.json");
  const std::string text((std::istreambuf_iterator<char>(summary)),
                         std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"outcome\": \"max_iterations\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"passed\": false"), std::string::npos) << text;
  EXPECT_NE(text.find("\"timing_ms\""), std::string::npos) << text;
}

TEST_F(RunCommandTest, DefaultEpisodePassesAndItsResolvedSpecReruns) {
  const fs::path out = scratch_ / "default";
  const CommandOutput result = RunPvsim("run --out " + out.string() + " --quiet");
  EXPECT_EQ(result.exit_code, 0) << result.err;
  const fs::path again = scratch_ / "again";
  const CommandOutput rerun =
      RunPvsim("run " + (out / "spec.yaml").string() + " --out " + again.string() + " --quiet");
  EXPECT_EQ(rerun.exit_code, 0) << rerun.err;
  EXPECT_EQ(ReadFileText(out / "log.csv"), ReadFileText(again / "log.csv"));
}

}  // namespace
}  // namespace pvsim::cli
