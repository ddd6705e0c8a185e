// Fuzz target of `pvsim report`'s readers: a run directory's summary.json and log.csv (the two
// parts of the input); a refusal must be one line naming one of them.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pvsim::fuzz::ScratchFolder scratch;
  if (size > (1 << 20)) return -1;
  const std::vector<std::string> parts = pvsim::fuzz::SplitParts(data, size, 2);
  const std::string run_dir = (scratch.root() / "run").string();
  const std::string summary = scratch.Write("run/summary.json", parts[0]);
  const std::string log = scratch.Write("run/log.csv", parts[1]);
  try {
    const std::string report = pvsim::cli::FormatReport(run_dir);
    if (report.rfind("pvsim report: ", 0) != 0) std::abort();
  } catch (const pvsim::InputError& error) {
    pvsim::fuzz::CheckRefusal(error, {summary, log});
  } catch (const std::exception& error) {
    pvsim::fuzz::Unexpected("report", error);
  }
  return 0;
}
