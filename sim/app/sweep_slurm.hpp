// `limo sweep FILE --slurm | --collect`: a sweep's grid as one Slurm job array (see
// slurm_array.hpp for the folder layout, docs/slurm.md for the cluster's side).
//
//   limo sweep FILE --slurm [--partition P] [--array-limit N] [--time T] [--wait] --out DIR
//   limo sweep FILE --slurm --resubmit-missing --out DIR     # only the failed/missing tasks
//   limo sweep FILE --collect --out DIR                      # sweep.csv, summary.md, plots
#pragma once

#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "harness/sweep.hpp"

namespace limo::sim::app {

/// The Slurm options of `limo sweep`.
struct SlurmSweepArgs {
  bool slurm = false;             ///< submit the grid as a job array
  bool collect = false;           ///< merge the finished runs of a Slurm sweep
  bool wait = false;              ///< with --slurm: block until the array ended
  bool resubmit_missing = false;  ///< with --slurm: only tasks without a result
  std::string partition;          ///< sbatch --partition; empty: the cluster's default
  int array_limit = 0;            ///< tasks at once (%N); 0: no limit
  std::string time_limit;         ///< sbatch --time per task; empty: the partition's default
  int cpus_per_task = 1;          ///< sbatch --cpus-per-task [CPUs]

  /// Any Slurm option given (the ones that need --slurm are checked by run_slurm_sweep).
  bool requested() const {
    return slurm || collect || wait || resubmit_missing || !partition.empty() || array_limit > 0 ||
           !time_limit.empty() || cpus_per_task != 1;
  }
};

/// Adds --slurm, --collect and their options to the `sweep` subcommand.
void add_slurm_options(CLI::App& sweep_cmd, SlurmSweepArgs& args);

/// Runs the Slurm mode that `args` asks for. Throws CLI::RuntimeError with the exit code:
/// 2 bad input or a refused submission, 1 some tasks without a result.
void run_slurm_sweep(const sweep::SweepSpec& spec, const std::filesystem::path& out,
                     const SlurmSweepArgs& args);

}  // namespace limo::sim::app
