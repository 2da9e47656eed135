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

}  // namespace limo::sim::app
