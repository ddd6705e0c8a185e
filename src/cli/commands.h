// @file The subcommands of pvsim: each Add...Command registers one subcommand and its callback on
// the app.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace pvsim::cli {

/// What every subcommand shares with main(): where the repo's data lives, and the exit code to
/// return.
struct CommandContext {
  std::string data_dir;  // repo root holding scenes/, models/ and textures/
  int exit_code = 0;     // set by a command: 0 passed, 1 ran but failed its pass criteria
};

/// `pvsim run [SPEC] [--set key=value]... [--out DIR] [--video] [--quiet]`.
void AddRunCommand(CLI::App& app, CommandContext& context);

/// `pvsim render ...`.
void AddRenderCommand(CLI::App& app, CommandContext& context);

/// `pvsim info ...`.
void AddInfoCommand(CLI::App& app, CommandContext& context);

/// `pvsim report RUN_DIR`: a one-screen summary of a run; an input error (exit 2) on a non-run
/// folder.
void AddReportCommand(CLI::App& app, CommandContext& context);

/// The text `pvsim report` prints for the run directory `run_dir`.
/// @throws InputError naming summary.json or log.csv and the field when they are missing or
/// malformed.
std::string FormatReport(const std::string& run_dir);

/// `pvsim sweep SPEC --trials N --seed S [--jobs J] [--shard i/n] --out DIR`: a resumable
/// Monte-Carlo sweep.
void AddSweepCommand(CLI::App& app, CommandContext& context);

/// `pvsim merge DIR... --out MERGED`: joins sweep shards into one result set.
void AddMergeCommand(CLI::App& app, CommandContext& context);

/// `pvsim import-urdf ARM.urdf --tool LINK [--camera-mount x y z roll pitch yaw] --out ARM.xml`.
void AddImportUrdfCommand(CLI::App& app, CommandContext& context);

}  // namespace pvsim::cli
