// Tests of the spec loader: defaults, a full file, --set overrides, malformed specs, round trip,
// sweeps.
#include "spec/spec_loader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/errors.h"
#include "core/types.h"
#include "spec/spec_keys.h"

namespace pvsim {
namespace spec {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kSpecsDir = std::string(PVSIM_SOURCE_DIR) + "/tests/data/specs";
const std::string kDataDir = kSpecsDir + "/data";

/// This process's folder of test directories in the system's temporary folder, removed at exit.
const fs::path& ProcessDirectory() {
  struct Folder {
    fs::path path = fs::temp_directory_path() / ("pvsim_spec_" + std::to_string(::getpid()));
    ~Folder() {
      std::error_code ignored;
      fs::remove_all(path, ignored);
    }
  };
  static const Folder folder;
  return folder.path;
}

/// A fresh directory for the current test in ProcessDirectory().
std::string TestDirectory() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "_" + info->name();
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const fs::path directory = ProcessDirectory() / name;
  fs::remove_all(directory);
  fs::create_directories(directory);
  return directory.string();
}

/// Writes `text` to <test dir>/<name> and returns its path.
std::string WriteFile(const std::string& text, const std::string& name = "run.yaml") {
  const std::string path = TestDirectory() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

/// The message of the InputError that loading throws, or "no error".
std::string LoadError(const std::string& path, const std::vector<std::string>& sets = {},
                      const std::string& data_dir = kDataDir) {
  try {
    LoadSpec(path, sets, data_dir);
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

/// The spec of EpisodeSpec{} with its paths resolved in the test data directory.
EpisodeSpec ResolvedDefaults() {
  EpisodeSpec spec;
  spec.scene = kDataDir + "/scenes/ur10e_target.xml";
  spec.target.texture = kDataDir + "/textures/chelsea.png";
  return spec;
}

TEST(LoadSpecTest, DefaultIsTheSmallThesisCase) {
  const EpisodeSpec spec = LoadSpec("", {}, kDataDir);
  EXPECT_EQ(spec.seed, 1);
  EXPECT_EQ(spec.scene, kDataDir + "/scenes/ur10e_target.xml");
  EXPECT_EQ(spec.target.texture, kDataDir + "/textures/chelsea.png");
  EXPECT_EQ(spec.camera.name, "wrist_camera");
  EXPECT_EQ(spec.camera.width, 320);
  EXPECT_EQ(spec.camera.height, 240);
  const Intrinsics intrinsics = Intrinsics::FromFovy(
      spec.camera.width, spec.camera.height, spec.camera.fovy_deg * 3.14159265358979323846 / 180.0);
  EXPECT_NEAR(intrinsics.fy, 870.0, 1e-9);
  EXPECT_NEAR(spec.camera.fovy_deg, 15.71, 0.005);
  EXPECT_EQ(spec.target.depth, 0.8);
  EXPECT_EQ(spec.start.translation, Eigen::Vector3d(0.01, 0.01, 0.02));
  EXPECT_EQ(spec.start.rotation_deg, Eigen::Vector3d(5, 5, 5));
  EXPECT_EQ(spec.start.frame, OffsetFrame::kObject);
  EXPECT_EQ(spec.start.rotation, RotationConvention::kRxyz);
  EXPECT_EQ(spec.features.type, FeatureType::kLwt);
  EXPECT_EQ(spec.features.levels, 2);
  EXPECT_EQ(spec.features.filter, vision::LiftingFilter::kCdf53);
  EXPECT_EQ(spec.features.interaction, vision::InteractionMode::kMean);
  EXPECT_EQ(spec.features.subbands, AllSubbands(2));
  EXPECT_EQ(spec.features.weights, std::vector<double>(7, 1.0));
  EXPECT_EQ(spec.control.law, ControlLawKind::kLm);
  EXPECT_EQ(spec.motion.mode, MotionMode::kDynamic);
  EXPECT_EQ(spec.lighting.preset, LightingPreset::kNominal);
  EXPECT_TRUE(spec.lighting.changes.empty());
  EXPECT_EQ(spec.stop.max_iterations, 1000);
  EXPECT_EQ(spec.pass.translation_mm, 0.5);
  EXPECT_EQ(spec.pass.rotation_deg, 0.05);
  EXPECT_EQ(spec.source.label(), "<default>");
}

TEST(LoadSpecTest, EmbeddedDefaultRestatesTheStructDefaults) {
  EXPECT_EQ(LoadSpec("", {}, kDataDir), ResolvedDefaults());
  // An empty file gives the same spec: the embedded YAML adds nothing to EpisodeSpec{}.
  EXPECT_EQ(LoadSpec(WriteFile(""), {}, kDataDir), ResolvedDefaults());
}

TEST(LoadSpecTest, DefaultSubbandsAreEveryOneCoarseToFine) {
  std::vector<std::string> names;
  for (const vision::Subband& subband : LoadSpec("", {}, kDataDir).features.subbands) {
    names.push_back(vision::SubbandName(subband));
  }
  EXPECT_THAT(names, ::testing::ElementsAre("A2", "H2", "V2", "D2", "H1", "V1", "D1"));
}

TEST(LoadSpecTest, FullFileSetsEveryKey) {
  const EpisodeSpec spec = LoadSpec(kSpecsDir + "/full.yaml", {}, kDataDir);
  const EpisodeSpec defaults = ResolvedDefaults();
  for (const internal::KeyRow& row : internal::KeyTable()) {
    EXPECT_FALSE(row.equal(spec, defaults)) << row.name << " keeps its default in full.yaml";
  }
  EXPECT_EQ(spec.seed, 42);
  EXPECT_EQ(spec.scene, kDataDir + "/scenes/other_scene.xml");  // found in the data directory
  EXPECT_EQ(spec.target.texture, kSpecsDir + "/poster.png");    // found beside the spec
  EXPECT_EQ(spec.arm, std::filesystem::path(kSpecsDir + "/../../../models/ur10e/ur10e.xml")
                          .lexically_normal()
                          .string());
  EXPECT_EQ(defaults.arm, "");  // the scene's own arm
  EXPECT_EQ(spec.camera.fovy_deg, 30.0);
  EXPECT_EQ(spec.start.rotation_deg, Eigen::Vector3d(-30, -25, 20));
  EXPECT_EQ(spec.start.frame, OffsetFrame::kCamera);
  EXPECT_EQ(spec.features.subbands, (std::vector<vision::Subband>{{vision::SubbandKind::kA, 3},
                                                                  {vision::SubbandKind::kH, 3},
                                                                  {vision::SubbandKind::kV, 1}}));
  EXPECT_EQ(spec.features.weights, (std::vector<double>{2.0, 1.0, 0.5}));
  EXPECT_EQ(spec.lighting.preset, LightingPreset::kThesisVariation);
  ASSERT_EQ(spec.lighting.changes.size(), 4u);
  const LightChange& ramp = spec.lighting.changes[0];
  EXPECT_EQ(ramp.light, "key");
  EXPECT_EQ(ramp.kind, ChangeKind::kRamp);
  EXPECT_EQ(ramp.start, 1.0);
  EXPECT_EQ(ramp.end, 3.0);
  EXPECT_EQ(ramp.from, std::vector<double>(3, 0.5));
  EXPECT_EQ(ramp.to, std::vector<double>(3, 0.65));
  const LightChange& sine = spec.lighting.changes[1];
  EXPECT_EQ(sine.field, LightField::kPos);
  EXPECT_EQ(sine.end, std::numeric_limits<double>::infinity());
  EXPECT_EQ(sine.amplitude, (std::vector<double>{0.1, 0.0, 0.0}));
  EXPECT_EQ(sine.period, 4.0);
  EXPECT_EQ(spec.lighting.changes[2].value, std::vector<double>{0.0});
  EXPECT_EQ(spec.lighting.changes[3].start, 0.0);
  EXPECT_EQ(spec.lighting.randomize.pos, (Range{-0.05, 0.05}));
  EXPECT_EQ(spec.sweep.translation_mm, (Range{10.0, 100.0}));
  ASSERT_EQ(spec.sweep.controllers.size(), 2u);
  EXPECT_EQ(spec.sweep.controllers[0].name, "pvs");
  EXPECT_EQ(
      spec.sweep.controllers[1].set,
      (std::map<std::string, std::string>{
          {"control.lambda", "20"}, {"features.normalize", "true"}, {"features.type", "lwt"}}));
  EXPECT_EQ(spec.source.path, kSpecsDir + "/full.yaml");
}

TEST(LoadSpecTest, SetOverridesApplyInOrder) {
  const EpisodeSpec spec =
      LoadSpec(kSpecsDir + "/full.yaml",
               {"control.lambda=5", "start.translation=[0.01,0,0]", "features.type=lwt",
                "control.lambda = 7", "camera={width: 800, height: 600}", "lighting.changes=[]"},
               kDataDir);
  EXPECT_EQ(spec.control.lambda, 7.0);
  EXPECT_EQ(spec.start.translation, Eigen::Vector3d(0.01, 0, 0));
  EXPECT_EQ(spec.features.type, FeatureType::kLwt);
  EXPECT_EQ(spec.camera.width, 800);
  EXPECT_EQ(spec.camera.height, 600);
  EXPECT_EQ(spec.camera.name, "overview");  // the rest of the section stays
  EXPECT_TRUE(spec.lighting.changes.empty());
  EXPECT_EQ(spec.source.sets.size(), 6u);
}

TEST(LoadSpecTest, SetPathsResolveAgainstTheWorkingDirectoryFirst) {
  const fs::path previous = fs::current_path();
  fs::current_path(kSpecsDir);
  const EpisodeSpec spec = LoadSpec("", {"target.texture=poster.png"}, kDataDir);
  const std::string error = LoadError("", {"target.texture=nowhere.png"});
  fs::current_path(previous);
  EXPECT_EQ(spec.target.texture, kSpecsDir + "/poster.png");
  EXPECT_EQ(error, "--set: target.texture: file not found: \"nowhere.png\" (tried " + kSpecsDir +
                       "/nowhere.png, " + kDataDir + "/nowhere.png)");
}

TEST(LoadSpecTest, EmptyArmKeepsTheScenesOwn) {
  EXPECT_EQ(LoadSpec("", {"arm=\"\""}, kDataDir).arm, "");
  EXPECT_EQ(LoadSpec("", {"arm=~"}, kDataDir).arm, "");
  EXPECT_EQ(LoadSpec(WriteFile("arm: \"\"\n"), {}, kDataDir), ResolvedDefaults());
}

TEST(LoadSpecTest, LevelsCarryTheDefaultSubbandsAndWeights) {
  const EpisodeSpec spec = LoadSpec("", {"features.levels=3"}, kDataDir);
  EXPECT_EQ(spec.features.subbands, AllSubbands(3));
  EXPECT_EQ(spec.features.weights, std::vector<double>(10, 1.0));
  // Explicit subbands keep their default weights in step with them.
  const EpisodeSpec chosen = LoadSpec("", {"features.subbands=[A2, D1]"}, kDataDir);
  EXPECT_EQ(chosen.features.weights, std::vector<double>(2, 1.0));
}

TEST(LoadSpecTest, DottedAndNestedKeysMix) {
  const EpisodeSpec spec = LoadSpec(
      WriteFile(
          "control.lambda: 3\nmotion:\n  mode: camera\nlighting.randomize:\n  seed_offset: 9\n"),
      {}, kDataDir);
  EXPECT_EQ(spec.control.lambda, 3.0);
  EXPECT_EQ(spec.motion.mode, MotionMode::kCamera);
  EXPECT_EQ(spec.lighting.randomize.seed_offset, 9);
}

TEST(LoadSpecTest, ResolvedSpecRoundTrips) {
  const std::vector<EpisodeSpec> specs = {
      LoadSpec("", {}, kDataDir), LoadSpec(kSpecsDir + "/full.yaml", {}, kDataDir),
      LoadSpec(kSpecsDir + "/full.yaml", {"control.mu=0.3", "camera.fovy_deg=12.345678901234567"},
               kDataDir),
      LoadSpec(kSpecsDir + "/sweep.yaml", {}, kDataDir)};
  for (const EpisodeSpec& spec : specs) {
    const std::string text = WriteResolvedSpec(spec);
    const std::string path = WriteFile(text, "resolved.yaml");
    // Paths are absolute: the reload needs no data directory.
    const EpisodeSpec reloaded = LoadSpec(path, {}, "");
    EXPECT_EQ(reloaded, spec) << text;
    const std::string again = WriteResolvedSpec(reloaded);
    EXPECT_EQ(again.substr(again.find("\nseed:")), text.substr(text.find("\nseed:")));
  }
}

TEST(LoadSpecTest, ResolvedSpecListsEveryKeyWithItsSource) {
  const EpisodeSpec spec = LoadSpec(kSpecsDir + "/full.yaml", {"control.lambda=5"}, kDataDir);
  const std::string text = WriteResolvedSpec(spec);
  EXPECT_THAT(text, StartsWith("# pvsim resolved episode spec"));
  EXPECT_THAT(text, HasSubstr("# source: " + kSpecsDir + "/full.yaml\n# --set control.lambda=5\n"));
  std::vector<internal::FlatEntry> entries;
  internal::Flatten(YAML::Load(text), "", internal::ReadContext{"resolved", "", {}}, entries);
  EXPECT_EQ(entries.size(), internal::KeyTable().size());
  EXPECT_THAT(text, HasSubstr("\ncontrol:\n  law: gn\n  gains: thesis\n  lambda: 5\n"));
}

TEST(LoadSpecTest, EqualityComparesEveryKeyButNotTheSource) {
  const EpisodeSpec a = LoadSpec("", {}, kDataDir);
  EpisodeSpec b = a;
  b.source.path = "elsewhere.yaml";
  EXPECT_EQ(a, b);
  b.lighting.randomize.exponent.max = 1.5;
  EXPECT_NE(a, b);
  b = a;
  b.sweep.controllers.push_back({"x", {}});
  EXPECT_NE(a, b);
}

TEST(ParseSetArgumentTest, SplitsAtTheFirstEquals) {
  const auto [key, value] = ParseSetArgument("lighting.changes=[{light: a=b}]");
  EXPECT_EQ(key, "lighting.changes");
  ASSERT_TRUE(value.IsSequence());
  EXPECT_EQ(value[0]["light"].Scalar(), "a=b");
}

TEST(ApplyOverridesTest, OverridesAreCheckedLikeSets) {
  const EpisodeSpec spec = LoadSpec("", {}, kDataDir);
  const EpisodeSpec changed = ApplyOverrides(
      spec, {{"control.lambda", YAML::Load("3")}, {"features", YAML::Load("{levels: 1}")}});
  EXPECT_EQ(changed.control.lambda, 3.0);
  EXPECT_EQ(changed.features.subbands, AllSubbands(1));
  EXPECT_EQ(changed.features.weights, std::vector<double>(4, 1.0));
  try {
    ApplyOverrides(spec, {{"control.lambda", YAML::Load("-1")}}, "trial 3");
    FAIL() << "no throw";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "trial 3: control.lambda: must be > 0, got -1");
  }
}

TEST(ApplyOverridesTest, LevelsOfAResolvedSpecStillCarryTheSubbands) {
  // After a round trip every key is explicit, yet the full subband set still follows the levels.
  const EpisodeSpec spec = LoadSpec("", {}, kDataDir);
  const EpisodeSpec reloaded = LoadSpec(WriteFile(WriteResolvedSpec(spec)), {}, "");
  EXPECT_EQ(ApplyOverrides(reloaded, {{"features.levels", YAML::Load("4")}}).features.subbands,
            AllSubbands(4));
}

// An error between several keys, none of them given by the override, names where the blamed key was
// given: an earlier --set, not the spec file (issue 13).
TEST(ApplyOverridesTest, ErrorsNameTheEarlierSetThatGaveTheBlamedKey) {
  // PVS ignores the levels; 5 levels of the 120x40 px region left by the border are too many.
  const EpisodeSpec spec = LoadSpec(WriteFile("features:\n  type: pvs\n"),
                                    {"features.levels=5", "features.border=100"}, kDataDir);
  try {
    ApplyOverrides(spec, {{"features.type", YAML::Load("lwt")}}, "trial 3");
    FAIL() << "no throw";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(),
                 "--set: features.levels: 5 levels shrink the 120x40 px feature image below 2 px");
  }
}

// The same for a sweep controller's set, checked at load on top of the --set values.
TEST(SweepControllerTest, ErrorsNameTheEarlierSetThatGaveTheBlamedKey) {
  const std::string path = WriteFile(
      "features:\n  type: pvs\nsweep:\n  controllers:\n    - name: lwt\n      set: "
      "{features.type: lwt}\n");
  EXPECT_EQ(LoadError(path, {"features.levels=5", "features.border=100"}),
            "--set: features.levels: 5 levels shrink the 120x40 px feature image below 2 px");
}

TEST(SweepControllerTest, ControllersApplyOnTopOfTheSpec) {
  const EpisodeSpec spec = LoadSpec(kSpecsDir + "/sweep.yaml", {"control.lambda=2"}, kDataDir);
  ASSERT_EQ(spec.sweep.controllers.size(), 4u);
  const EpisodeSpec pvs = ApplyController(spec, spec.sweep.controllers[0]);
  EXPECT_EQ(pvs.features.type, FeatureType::kPvs);
  EXPECT_EQ(pvs.control.lambda, 2.0);
  EXPECT_EQ(pvs.features.subbands, spec.features.subbands);
  const EpisodeSpec lwt3 = ApplyController(spec, spec.sweep.controllers[1]);
  EXPECT_EQ(lwt3.features.subbands, AllSubbands(3));
  EXPECT_EQ(lwt3.features.weights, std::vector<double>(10, 1.0));
  const EpisodeSpec poster = ApplyController(spec, spec.sweep.controllers[2]);
  EXPECT_EQ(poster.target.texture, kSpecsDir + "/poster.png");  // beside sweep.yaml
  EXPECT_EQ(poster.control.lambda, 5.0);
  // The stored value is canonical: the absolute path.
  EXPECT_EQ(spec.sweep.controllers[2].set.at("target.texture"), "\"" + kSpecsDir + "/poster.png\"");
  const EpisodeSpec dimming = ApplyController(spec, spec.sweep.controllers[3]);
  ASSERT_EQ(dimming.lighting.changes.size(), 1u);
  EXPECT_EQ(dimming.lighting.changes[0].to, std::vector<double>(3, 0.5));
  EXPECT_EQ(dimming.source.controller, "dimming");
  EXPECT_TRUE(spec.lighting.changes.empty());
}

TEST(DescribeKeysTest, ListsEveryKeyWithTypeAndDefault) {
  const std::string text = DescribeKeys();
  for (const internal::KeyRow& row : internal::KeyTable()) {
    EXPECT_THAT(text, HasSubstr("\n" + row.name + " ")) << row.name;
  }
  EXPECT_THAT(text, ::testing::ContainsRegex("\ncontrol\\.lambda +number > 0 +15 +gain lambda"));
  EXPECT_THAT(text, ::testing::ContainsRegex("\nfeatures\\.type +one of pvs\\|lwt +lwt "));
  EXPECT_THAT(text, ::testing::ContainsRegex("\ncamera\\.fovy_deg .* 15\\.7066266039564"));
}

/// One malformed input: spec text (empty: no file), --set arguments and the expected message, where
/// {file} stands for the spec path, {dir} for its directory and {data} for the data directory.
struct Malformed {
  const char* name;
  const char* yaml;
  std::vector<std::string> sets;
  const char* expected;
};

void PrintTo(const Malformed& malformed, std::ostream* out) { *out << malformed.name; }

class MalformedSpecTest : public ::testing::TestWithParam<Malformed> {};

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos;
       at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

TEST_P(MalformedSpecTest, NamesFileFieldAndProblem) {
  const Malformed& malformed = GetParam();
  const std::string path = WriteFile(malformed.yaml);
  std::string expected = Replace(malformed.expected, "{file}", path);
  expected = Replace(expected, "{dir}", fs::path(path).parent_path().string());
  expected = Replace(expected, "{data}", kDataDir);
  EXPECT_EQ(LoadError(path, malformed.sets), expected);
}

const char kTwoControllers[] = R"(sweep:
  controllers:
    - name: a
      set: {features.type: pvs}
    - name: b
      set:
        features.typ: lwt
)";

INSTANTIATE_TEST_SUITE_P(
    Table, MalformedSpecTest,
    ::testing::Values(
        Malformed{"UnknownSection",
                  "contol:\n  lambda: 3\n",
                  {},
                  "{file}: contol.lambda: unknown key (did you mean control.lambda?)"},
        Malformed{"UnknownKey",
                  "features:\n  typ: pvs\n",
                  {},
                  "{file}: features.typ: unknown key (did you mean features.type?)"},
        Malformed{"KeyInTheWrongSection",
                  "lambda: 3\n",
                  {},
                  "{file}: lambda: unknown key (did you mean control.lambda?)"},
        Malformed{"AmbiguousKeyName",
                  "camera:\n  depth: 1\n",
                  {},
                  "{file}: camera.depth: unknown key (did you mean target.depth or "
                  "features.depth?)"},
        Malformed{"NoSuggestion", "colour: red\n", {}, "{file}: colour: unknown key"},
        Malformed{"WrongType",
                  "camera:\n  width: wide\n",
                  {},
                  "{file}: camera.width: expected an integer, got \"wide\""},
        Malformed{"FractionalInteger",
                  "stop:\n  max_iterations: 2.5\n",
                  {},
                  "{file}: stop.max_iterations: expected an integer, got 2.5"},
        Malformed{"NegativeGain",
                  "control:\n  lambda: -3\n",
                  {},
                  "{file}: control.lambda: must be > 0, got -3"},
        Malformed{"ListOfWrongLength",
                  "start:\n  translation: [0.01, 0]\n",
                  {},
                  "{file}: start.translation: expected a list of 3 numbers, got [0.01, 0]"},
        Malformed{"ArmBaseTurnOfTwoAngles",
                  "arm_base:\n  rpy_deg: [0, 90]\n",
                  {},
                  "{file}: arm_base.rpy_deg: expected a list of 3 numbers, got [0, 90]"},
        Malformed{"ArmBaseInfinitelyFar",
                  "arm_base:\n  translation: [0.3, .inf, 0]\n",
                  {},
                  "{file}: arm_base.translation: expected a list of 3 numbers, got [0.3, .inf, 0]"},
        Malformed{"BadEnumWithSuggestion",
                  "features:\n  type: pvz\n",
                  {},
                  "{file}: features.type: must be one of pvs|lwt, got \"pvz\" (did you mean pvs?)"},
        Malformed{"BadEnum",
                  "motion:\n  mode: teleport\n",
                  {},
                  "{file}: motion.mode: must be one of camera|kinematic|dynamic, got \"teleport\""},
        Malformed{"BadBool",
                  "features:\n  normalize: maybe\n",
                  {},
                  "{file}: features.normalize: expected true or false, got \"maybe\""},
        Malformed{"MissingTexture",
                  "target:\n  texture: missing.png\n",
                  {},
                  "{file}: target.texture: file not found: \"missing.png\" (tried "
                  "{dir}/missing.png, {data}/missing.png)"},
        Malformed{"MissingArm",
                  "arm: no_arm.xml\n",
                  {},
                  "{file}: arm: file not found: \"no_arm.xml\" (tried "
                  "{dir}/no_arm.xml, {data}/no_arm.xml)"},
        Malformed{"MissingScene",
                  "scene: /no/such/scene.xml\n",
                  {},
                  "{file}: scene: file not found: \"/no/such/scene.xml\" (tried "
                  "/no/such/scene.xml)"},
        Malformed{"DeviceAsTexture",
                  "target:\n  texture: /dev/zero\n",
                  {},
                  "{file}: target.texture: /dev/zero is not a regular file (a folder, FIFO, device "
                  "or socket)"},
        Malformed{"FolderAsArm",
                  "arm: /tmp\n",
                  {},
                  "{file}: arm: /tmp is not a regular file (a folder, FIFO, device or socket)"},
        Malformed{"LevelsOutOfRange",
                  "features:\n  levels: 6\n",
                  {},
                  "{file}: features.levels: must be in [1, 5], got 6"},
        Malformed{"SubbandNotInLevels",
                  "features:\n  levels: 1\n  subbands: [A1, H2]\n",
                  {},
                  "{file}: features.subbands: subband H2 does not exist with features.levels = 1 "
                  "(valid: A1, H1, V1, D1)"},
        Malformed{"BadSubbandName",
                  "features:\n  subbands: [A2, X1]\n",
                  {},
                  "{file}: features.subbands[1]: must be a subband name (A<J>, H<j>, V<j> or D<j>, "
                  "e.g. H1), got \"X1\""},
        Malformed{"DuplicateSubband",
                  "features:\n  subbands: [A2, H1, H1]\n",
                  {},
                  "{file}: features.subbands[2]: duplicate subband H1"},
        Malformed{"WeightsOfWrongLength",
                  "features:\n  weights: [1, 2]\n",
                  {},
                  "{file}: features.weights: features.weights has 2 entries but features.subbands "
                  "has 7"},
        Malformed{"ZeroWeight",
                  "features:\n  subbands: [A2]\n  weights: [0]\n",
                  {},
                  "{file}: features.weights[0]: must be > 0, got 0"},
        Malformed{"RampEndingBeforeStart",
                  "lighting:\n  changes:\n    - {light: key, field: diffuse, kind: ramp, start: 2, "
                  "end: 1, from: [1, 1, 1], to: [2, 2, 2]}\n",
                  {},
                  "{file}: lighting.changes[0].end: a ramp ending before it starts: must be > "
                  "start (2), got 1"},
        Malformed{"NegativeColour",
                  "lighting:\n  changes:\n    - {light: key, field: diffuse, kind: step, value: "
                  "[0.5, -0.2, 0.5]}\n",
                  {},
                  "{file}: lighting.changes[0].value[1]: must be >= 0, got -0.2"},
        Malformed{
            "UnknownLightField",
            "lighting:\n  changes:\n    - {light: key, field: colour, kind: step, value: 1}\n",
            {},
            "{file}: lighting.changes[0].field: must be one of diffuse|ambient|specular|pos|"
            "dir|attenuation|cutoff|exponent|active|castshadow, got \"colour\""},
        Malformed{"UnknownChangeKey",
                  "lighting:\n  changes:\n    - {light: key, field: cutoff, kind: step, valu: 1}\n",
                  {},
                  "{file}: lighting.changes[0].valu: unknown key (did you mean value?); a change "
                  "takes light, field, kind, start, end, value, from, to, amplitude, period"},
        Malformed{"KeyNotUsedByTheKind",
                  "lighting:\n  changes:\n    - {light: key, field: cutoff, kind: step, value: 1, "
                  "period: 2}\n",
                  {},
                  "{file}: lighting.changes[0].period: not used by a step change (it takes light, "
                  "field, kind, value, start)"},
        Malformed{"RampOfAnOnOffField",
                  "lighting:\n  changes:\n    - {light: key, field: active, kind: ramp, end: 2, "
                  "from: 0, to: 1}\n",
                  {},
                  "{file}: lighting.changes[0].kind: must be step for the on/off field active, got "
                  "ramp"},
        Malformed{"MissingChangeValue",
                  "lighting:\n  changes:\n    - {light: key, field: exponent, kind: sine, "
                  "period: 2}\n",
                  {},
                  "{file}: lighting.changes[0].amplitude: missing (a sine change takes light, "
                  "field, kind, amplitude, period, start, end)"},
        Malformed{"SecondDocument",
                  "control:\n  lambda: 3\n---\ncontrol:\n  lambda: 5\n",
                  {},
                  "{file}: holds more than one YAML document (the second at line 3, after '---' "
                  "or '...'); a spec is one document"},
        // yaml-cpp 0.7's LoadAll looped forever on these, filling the memory (found by fuzzing).
        Malformed{"StrayComma",
                  ",",
                  {},
                  "{file}: YAML syntax error at line 1, column 1: a token that starts no node (a "
                  "',' outside a [list] or {map}?)"},
        Malformed{"StrayCommaBeforeADirective",
                  ",%\xdb\xdb",
                  {},
                  "{file}: YAML syntax error at line 1, column 1: a token that starts no node (a "
                  "',' outside a [list] or {map}?)"},
        Malformed{"SecondDocumentInASetValue",
                  "",
                  {"seed=3\n---\n4"},
                  "--set: seed: the value holds more than one YAML document (the second at line "
                  "2, after '---' or '...'); a value is one document"},
        Malformed{"SyntaxError",
                  "camera:\n  width: 320\nstart: [0.01, 0\nseed: 3\n",
                  {},
                  "{file}: YAML syntax error at line 4, column 5: end of sequence flow not found"},
        Malformed{"TopLevelList",
                  "- seed\n- scene\n",
                  {},
                  "{file}: expected a map of keys (seed, scene, camera, ...), got a list"},
        Malformed{"SectionNotAMap",
                  "camera: 3\n",
                  {},
                  "{file}: camera: expected a map of camera.* keys, got 3"},
        Malformed{"DuplicateKey",
                  "control:\n  lambda: 1\n  lambda: 2\n",
                  {},
                  "{file}: control.lambda: duplicate key (lines 2 and 3)"},
        Malformed{"DuplicateDottedAndNested",
                  "control.mu: 1\ncontrol:\n  mu: 2\n",
                  {},
                  "{file}: control.mu: duplicate key (lines 1 and 3)"},
        Malformed{"DuplicateSection",
                  "camera: {width: 100}\ncamera: {height: 100}\n",
                  {},
                  "{file}: camera: duplicate key (line 2)"},
        Malformed{"PeriodNotAMultipleOfTheTimestep",
                  "control:\n  period: 0.041\n",
                  {},
                  "{file}: control.period: control.period (0.041 s) must be a whole multiple of "
                  "motion.timestep (0.002 s) in dynamic mode"},
        Malformed{"PeriodOfTooManyPhysicsSteps",
                  "control:\n  period: 100\n",
                  {},
                  "{file}: control.period: control.period (100 s) is 50000 steps of "
                  "motion.timestep (0.002 s); at most 10000 per period in dynamic mode"},
        Malformed{"TimestepOfTooManyPhysicsSteps",
                  "motion:\n  timestep: 1.0e-9\n",
                  {},
                  "{file}: motion.timestep: control.period (0.04 s) is 40000000 steps of "
                  "motion.timestep (1e-09 s); at most 10000 per period in dynamic mode"},
        Malformed{"SetPeriodBeyondAnInt",
                  "",
                  {"control.period=1e12"},
                  "--set: control.period: control.period (1000000000000 s) is 500000000000000 "
                  "steps of motion.timestep (0.002 s); at most 10000 per period in dynamic mode"},
        Malformed{"SetIterationsBeyond32Bits",
                  "",
                  {"stop.max_iterations=4294967297"},
                  "--set: stop.max_iterations: must be in [1, 1000000], got 4294967297"},
        Malformed{"SetWindowOf2To32",
                  "",
                  {"stop.stall_window=4294967296"},
                  "--set: stop.stall_window: must be in [1, 1000000], got 4294967296"},
        Malformed{"IterationsBeyondTheLogsBound",
                  "stop:\n  max_iterations: 2147483647\n",
                  {},
                  "{file}: stop.max_iterations: must be in [1, 1000000], got 2147483647"},
        Malformed{"StageCapOf2To32",
                  "schedule:\n  stage_max_iterations: 4294967296\n",
                  {},
                  "{file}: schedule.stage_max_iterations: must be in [1, 1000000], got "
                  "4294967296"},
        Malformed{"ScaleSpaceOfTooManyStages",
                  "schedule:\n  blur_sigma_px: [17, 16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, "
                  "3, 2, 0]\n",
                  {},
                  "{file}: schedule.blur_sigma_px: at most 16 stages, got 17"},
        Malformed{"BorderNarrowerThanTheGradient",
                  "features:\n  border: 0\n",
                  {},
                  "{file}: features.border: must be >= 3 for the visp7 gradient, got 0"},
        Malformed{"SetBorderNarrowerThanTheGradient",
                  "features:\n  gradient: central8\n",
                  {"features.border=3"},
                  "--set: features.border: must be >= 4 for the central8 gradient, got 3"},
        Malformed{"SetBorderBeforeTheFeatureType",
                  "",
                  {"features.border=0", "features.type=lwt"},
                  "--set: features.border: must be >= 3 for the visp7 gradient, got 0"},
        Malformed{"FieldOfViewTheWorldRefuses",
                  "camera:\n  fovy_deg: 175\n",
                  {},
                  "{file}: camera.fovy_deg: must be in (0, 170), got 175"},
        Malformed{"ZeroManipulabilityThreshold",
                  "motion:\n  manipulability_threshold: 0\n",
                  {},
                  "{file}: motion.manipulability_threshold: must be > 0, got 0"},
        Malformed{"TimestepTooLong",
                  "motion:\n  timestep: 0.005\n",
                  {},
                  "{file}: motion.timestep: must be in (0, 0.002], got 0.005"},
        Malformed{"BorderTooWide",
                  "features:\n  border: 117\n",
                  {},
                  "{file}: features.border: a border of 117 px leaves 86x6 px of the 320x240 "
                  "image (at least 8x8 needed)"},
        Malformed{"OddVideoWidth",
                  "video:\n  width: 641\n",
                  {},
                  "{file}: video.width: must be even, got 641"},
        Malformed{"RangeMinAboveMax",
                  "sweep:\n  rotation_deg: [20, 5]\n",
                  {},
                  "{file}: sweep.rotation_deg: min must be <= max, got [20, 5]"},
        Malformed{"SetWithoutEquals",
                  "",
                  {"features.type"},
                  "--set: features.type: expected key=value, e.g. --set control.lambda=5"},
        Malformed{"SetNotAList",
                  "",
                  {"start.translation=abc"},
                  "--set: start.translation: expected a list of 3 numbers, got \"abc\""},
        Malformed{"SetUnknownKey",
                  "",
                  {"features.typ=pvs"},
                  "--set: features.typ: unknown key (did you mean features.type?)"},
        Malformed{"SetEmptyValue",
                  "",
                  {"control.mu="},
                  "--set: control.mu: expected a number, got nothing"},
        Malformed{"SetBlamedForACrossKeyProblem",
                  "features:\n  subbands: [A2, H2]\n",
                  {"features.levels=1"},
                  "--set: features.levels: subband A2 does not exist with features.levels = 1 "
                  "(valid: A1, H1, V1, D1)"},
        Malformed{"ControllerUnknownKey",
                  kTwoControllers,
                  {},
                  "{file}: sweep.controllers[1].set.features.typ: unknown key (did you mean "
                  "features.type?)"},
        Malformed{"ControllerBadValue",
                  "sweep:\n  controllers:\n    - {name: a, set: {control.lambda: 0}}\n",
                  {},
                  "{file}: sweep.controllers[0].set.control.lambda: must be > 0, got 0"},
        Malformed{"ControllerCrossKeyProblem",
                  "features:\n  subbands: [A2, H2]\nsweep:\n  controllers:\n    - name: a\n      "
                  "set: {features: {levels: 1}}\n",
                  {},
                  "{file}: sweep.controllers[0].set.features.levels: subband A2 does not exist "
                  "with features.levels = 1 (valid: A1, H1, V1, D1)"},
        Malformed{"ControllerSetsTheSweep",
                  "sweep:\n  controllers:\n    - {name: a, set: {sweep.levels: 2}}\n",
                  {},
                  "{file}: sweep.controllers[0].set.sweep.levels: cannot be set per controller"},
        Malformed{"ControllerWithoutName",
                  "sweep:\n  controllers:\n    - {set: {seed: 2}}\n",
                  {},
                  "{file}: sweep.controllers[0].name: missing (every controller needs a name)"},
        Malformed{"ControllerNamesRepeat",
                  "sweep:\n  controllers:\n    - {name: a}\n    - {name: a}\n",
                  {},
                  "{file}: sweep.controllers[1].name: duplicate controller name \"a\""}),
    [](const ::testing::TestParamInfo<Malformed>& info) { return std::string(info.param.name); });

TEST(LoadSpecErrorTest, AFifoOrAFileOfMoreThan64MiBIsRefusedUnread) {
  const std::string directory = TestDirectory();
  const std::string fifo = directory + "/scene.xml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(LoadError("", {"scene=" + fifo}),
            "--set: scene: " + fifo + " is not a regular file (a folder, FIFO, device or socket)");
  const std::string huge = directory + "/huge.png";
  { std::ofstream create(huge); }
  std::filesystem::resize_file(huge, (std::uintmax_t{64} << 20) + 1);  // sparse: nothing written
  EXPECT_EQ(LoadError("", {"target.texture=" + huge}),
            "--set: target.texture: " + huge + " is larger than 64 MiB");
}

// A loop of symbolic links was "file not found", as if nothing were there.
TEST(LoadSpecErrorTest, ALoopOfSymbolicLinksIsNamedAsOne) {
  const std::string directory = TestDirectory();
  std::filesystem::create_symlink("b.xml", directory + "/a.xml");
  std::filesystem::create_symlink("a.xml", directory + "/b.xml");
  EXPECT_EQ(LoadError("", {"arm=" + directory + "/a.xml"}),
            "--set: arm: " + directory + "/a.xml is a loop of symbolic links");
}

TEST(LoadSpecErrorTest, MissingSpecFile) {
  EXPECT_EQ(LoadError("no/such/run.yaml"), "no/such/run.yaml: cannot open the spec file");
}

TEST(LoadSpecErrorTest, SetValueThatIsNotYaml) {
  EXPECT_THAT(LoadError("", {"camera.width=[1,"}),
              StartsWith("--set: camera.width: the value is not valid YAML: "));
}

TEST(LoadSpecErrorTest, MissingDefaultFileNamesTheDefault) {
  // The specs directory has no scenes/: the default scene cannot be found there.
  EXPECT_EQ(LoadError("", {}, kSpecsDir),
            "<default>: scene: file not found: \"scenes/ur10e_target.xml\" (tried " + kSpecsDir +
                "/scenes/ur10e_target.xml) (the default; set scene to change it)");
}

}  // namespace
}  // namespace spec
}  // namespace pvsim
