// The `limo` verbs. Each cmd_<verb>.cpp adds its subcommand to the program; main.cpp calls
// every register_* function once. A verb reports bad input by printing a message naming the
// file and line or field to stderr and throwing CLI::RuntimeError(2).
#pragma once

#include <CLI/CLI.hpp>

namespace limo::sim::app {

/// Exit code for bad input (malformed file, unknown value, missing file).
inline constexpr int kExitBadInput = 2;

/// `limo eval`: trajectory metrics of an estimate against ground truth, JSON on stdout.
void register_eval(CLI::App& app);
/// `limo run`: a scenario in the loop, its run folder, exit 0 pass / 1 fail / 2 bad input.
void register_run(CLI::App& app);
/// `limo export`: a scenario's sensor streams in a KITTI-like layout.
void register_export(CLI::App& app);
/// `limo summary`: the table of a results folder's runs.
void register_summary(CLI::App& app);
/// `limo sweep`: a parameter sweep's grid of runs, sweep.csv, summary.md and plots.
void register_sweep(CLI::App& app);
/// `limo report`: HTML report (with renders) of a run, sweep or results folder.
void register_report(CLI::App& app);
/// `limo view`: a scenario live in a window.
void register_view(CLI::App& app);

}  // namespace limo::sim::app
