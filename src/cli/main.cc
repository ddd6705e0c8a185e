// pvsim's entry point: parses the subcommand, runs it, and turns every error into one line and
// exit 2.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "cli/commands.h"
#include "core/errors.h"

int main(int argc, char** argv) {
  CLI::App app{"pvsim: photometric visual servoing of a simulated 6-DoF arm (MuJoCo + OSMesa)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", PVSIM_VERSION);
  pvsim::cli::CommandContext context;
  context.data_dir = PVSIM_DATA_DIR;
  pvsim::cli::AddRunCommand(app, context);
  pvsim::cli::AddRenderCommand(app, context);
  pvsim::cli::AddInfoCommand(app, context);
  pvsim::cli::AddImportUrdfCommand(app, context);
  pvsim::cli::AddReportCommand(app, context);
  pvsim::cli::AddSweepCommand(app, context);
  pvsim::cli::AddMergeCommand(app, context);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() == 0) return app.exit(error);  // --help, --version
    std::fprintf(stderr, "pvsim: command line: %s (see pvsim --help)\n", error.what());
    return 2;
  } catch (const pvsim::InputError& error) {
    std::fprintf(stderr, "pvsim: %s\n", error.what());
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "pvsim: %s\n", error.what());
    return 2;
  }
  return context.exit_code;
}
