// Fuzz target of the sweep readers: a sweep folder's sweep.json and trials.jsonl (the two parts of
// the input) read as `pvsim merge` and a resumed `pvsim sweep` read them; a refusal must be one
// line naming one of the folder's files or --out.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "sweeps/sweep_directory.h"
#include "sweeps/sweep_merge.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pvsim::fuzz::ScratchFolder scratch;
  if (size > (1 << 20)) return -1;
  const std::vector<std::string> parts = pvsim::fuzz::SplitParts(data, size, 2);
  scratch.Reset();
  const std::string shard = (scratch.root() / "shard").string();
  const std::string merged = (scratch.root() / "merged").string();
  scratch.Write("shard/sweep.json", parts[0]);
  const std::string trials = scratch.Write("shard/trials.jsonl", parts[1]);
  std::vector<std::string> files = {"command line", "--out", "--seed", "--trials", "--shard"};
  for (const std::string& dir : {shard, merged}) {
    for (const char* name : {"", "/sweep.json", "/trials.jsonl", "/trials.csv", "/spec.yaml",
                             "/results.csv", "/results.json", "/results.md", "/.lock"}) {
      files.push_back(dir + name);
    }
  }
  try {
    pvsim::sweeps::ReadManifest(shard);
    pvsim::sweeps::ReadTrialRecords(trials, /*repair=*/false);
    const pvsim::sweeps::MergeReport report = pvsim::sweeps::MergeSweeps({shard}, merged);
    // The merged folder is a sweep folder too: it reads back, and a resume opens it.
    const pvsim::sweeps::SweepManifest again = pvsim::sweeps::ReadManifest(merged);
    if (static_cast<int>(pvsim::sweeps::ReadTrialRecords(merged + "/trials.jsonl", false).size()) !=
        report.records) {
      std::fprintf(stderr, "pvsim fuzz (sweep): the merged folder lost records\n");
      std::abort();
    }
    const pvsim::sweeps::SweepDirectory resumed(shard, pvsim::sweeps::ReadManifest(shard));
    (void)again;
    (void)resumed;
  } catch (const pvsim::InputError& error) {
    pvsim::fuzz::CheckRefusal(error, files);
  } catch (const std::exception& error) {
    pvsim::fuzz::Unexpected("sweep", error);
  }
  return 0;
}
