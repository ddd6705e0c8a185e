// `pvsim run` as a user meets it: malformed specs and options exit 2 with one line naming the file
// and field and leave no run directory; a failing episode exits 1 with a complete run directory.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stderr followed by stdout
};

CommandResult RunPvsim(const std::string& arguments) {
  const std::string command = std::string(PVSIM_BINARY_DIR) + "/pvsim " + arguments + " 2>&1";
  CommandResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  while (std::fgets(buffer.data(), buffer.size(), pipe)) result.output += buffer.data();
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// Lines that are not the GL renderer's one-time log line.
std::string ErrorLines(const std::string& output) {
  std::string lines;
  std::size_t start = 0;
  while (start < output.size()) {
    const std::size_t end = output.find('\n', start);
    const std::string line = output.substr(start, end - start);
    if (line.rfind("pvsim: GL renderer:", 0) != 0 && !line.empty()) lines += line + "\n";
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return lines;
}

class RunCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = fs::temp_directory_path() / ("pvsim_run_command_test_" + std::to_string(::getpid()));
    fs::remove_all(scratch_);
    fs::create_directories(scratch_);
  }
  void TearDown() override { fs::remove_all(scratch_); }

  std::string WriteSpec(const std::string& name, const std::string& text) {
    const fs::path path = scratch_ / name;
    std::ofstream(path) << text;
    return path.string();
  }

  fs::path scratch_;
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
      {"unreachable start", "start:\n  frame: camera\n  translation: [0, 0, -1.5]\n", "",
       "start.translation: start pose unreachable"},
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
    const CommandResult result = RunPvsim(arguments);
    EXPECT_EQ(result.exit_code, 2) << malformed.what << "\n" << result.output;
    const std::string errors = ErrorLines(result.output);
    EXPECT_EQ(std::count(errors.begin(), errors.end(), '\n'), 1)
        << malformed.what << ": " << errors;
    EXPECT_NE(errors.find(malformed.expected), std::string::npos)
        << malformed.what << ": " << errors;
    if (!malformed.spec_text.empty()) {
      EXPECT_NE(errors.find("bad.yaml"), std::string::npos) << malformed.what << ": " << errors;
    }
    EXPECT_FALSE(fs::exists(out)) << malformed.what;
    for (const fs::directory_entry& entry : fs::directory_iterator(scratch_)) {
      EXPECT_EQ(entry.path().filename().string().find(".run.partial"), std::string::npos)
          << malformed.what;
    }
  }
}

TEST_F(RunCommandTest, FailedEpisodeExitsOneWithACompleteRunDirectory) {
  const fs::path out = scratch_ / "failed";
  const CommandResult result =
      RunPvsim("run --set stop.max_iterations=3 --out " + out.string() + " --quiet");
  EXPECT_EQ(result.exit_code, 1) << result.output;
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
  const CommandResult result = RunPvsim("run --out " + out.string() + " --quiet");
  EXPECT_EQ(result.exit_code, 0) << result.output;
  const fs::path again = scratch_ / "again";
  const CommandResult rerun =
      RunPvsim("run " + (out / "spec.yaml").string() + " --out " + again.string() + " --quiet");
  EXPECT_EQ(rerun.exit_code, 0) << rerun.output;
  std::ifstream first(out / "log.csv"), second(again / "log.csv");
  const std::string a((std::istreambuf_iterator<char>(first)), std::istreambuf_iterator<char>());
  const std::string b((std::istreambuf_iterator<char>(second)), std::istreambuf_iterator<char>());
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace pvsim::cli
