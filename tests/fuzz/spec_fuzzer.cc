// Fuzz target of the spec loader: a YAML spec file, then --set overrides (one per line after the
// part separator); a refusal must be one line naming the file or --set, and an accepted spec must
// reload from its resolved form as the same spec.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "spec/spec_loader.h"
#include "sweeps/sweep_directory.h"

namespace {

using pvsim::fuzz::CheckRefusal;

// Lines of `text`, each a --set argument; at most a few, as a command line would give.
std::vector<std::string> SetArguments(const std::string& text) {
  std::vector<std::string> sets;
  std::istringstream lines(text);
  std::string line;
  while (sets.size() < 16 && std::getline(lines, line)) {
    if (!line.empty()) sets.push_back(line);
  }
  return sets;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pvsim::fuzz::ScratchFolder scratch;
  if (size > pvsim::spec::kMaxSpecBytes / 8) return -1;  // the size bound has its own unit test
  const std::vector<std::string> parts = pvsim::fuzz::SplitParts(data, size, 2);
  const std::string path = scratch.Write("spec.yaml", parts[0]);
  const std::vector<std::string> sets = SetArguments(parts[1]);
  pvsim::spec::EpisodeSpec spec;
  try {
    spec = pvsim::spec::LoadSpec(path, sets, PVSIM_SOURCE_DIR);
  } catch (const pvsim::InputError& error) {
    CheckRefusal(error, {path, "--set"});
    return 0;
  } catch (const std::exception& error) {
    pvsim::fuzz::Unexpected("spec", error);
  }
  // Every run writes its resolved spec, and `pvsim run DIR/spec.yaml` must repeat it exactly.
  const std::string resolved = pvsim::spec::WriteResolvedSpec(spec);
  const std::string again_path = scratch.Write("resolved.yaml", resolved);
  try {
    const std::string again =
        pvsim::spec::WriteResolvedSpec(pvsim::spec::LoadSpec(again_path, {}, PVSIM_SOURCE_DIR));
    const std::string difference = pvsim::sweeps::SpecDifference(resolved, again);
    if (!difference.empty()) {
      std::fprintf(stderr, "pvsim fuzz (spec): the resolved spec reloads differently: %s\n",
                   difference.c_str());
      std::abort();
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "pvsim fuzz (spec): the resolved spec does not reload: %s\n%s\n",
                 error.what(), resolved.c_str());
    std::abort();
  }
  return 0;
}
