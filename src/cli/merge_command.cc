// `pvsim merge DIR... --out MERGED`: joins the folders of a sweep's shards into one result set.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "sweeps/sweep_merge.h"

namespace pvsim::cli {
namespace {

struct MergeArguments {
  std::vector<std::string> dirs;
  std::string out;
  bool quiet = false;
};

int RunMergeCommand(const MergeArguments& arguments) {
  const sweeps::MergeReport report = sweeps::MergeSweeps(arguments.dirs, arguments.out);
  if (!arguments.quiet) {
    const int expected =
        report.manifest.trials * static_cast<int>(report.manifest.controllers.size());
    std::printf(
        "pvsim merge: %zu folders, seed %lld, %d of %d episodes (%d found twice, equal)%s\n",
        arguments.dirs.size(), static_cast<long long>(report.manifest.seed), report.records,
        expected, report.duplicates,
        report.complete ? ""
                        : "; incomplete: missing trials can be run with pvsim "
                          "sweep ... --out MERGED");
    std::printf(
        "  outputs     %s/{sweep.json, spec.yaml, trials.jsonl, trials.csv, results.csv, "
        "results.json, "
        "results.md}\n\n%s",
        arguments.out.c_str(), sweeps::ResultsMarkdown(report.results).c_str());
  }
  return report.complete ? 0 : 1;
}

}  // namespace

void AddMergeCommand(CLI::App& app, CommandContext& context) {
  auto arguments = std::make_shared<MergeArguments>();
  CLI::App* command = app.add_subcommand("merge",
                                         "Join sweep shard folders into one result set; exit 0 "
                                         "complete, 1 trials missing, 2 bad input");
  command->add_option("dirs", arguments->dirs, "Sweep folders (shards of one sweep)")->required();
  command->add_option("--out", arguments->out, "Merged folder to write")->required();
  command->add_flag("--quiet", arguments->quiet, "No summary");
  command->callback([arguments, &context] { context.exit_code = RunMergeCommand(*arguments); });
}

}  // namespace pvsim::cli
