#pragma once
// `arthro sweep slurm`: a Slurm job array that runs a sweep (or, without a table, a
// sensitivity study) one shard per array task, and a merge job that runs after them all.
#include <string>

#include "pipeline/display.h"

namespace arthro::pipeline {

struct SlurmOptions {
  std::string config;        ///< study config
  std::string table;         ///< parameter table of a sweep; empty: the study's sensitivity design
  std::string out;           ///< folder of the scripts, shards/, logs/ and merged/
  int shards = 0;            ///< array tasks
  int cpus_per_task = 2;
  std::string time = "02:00:00";  ///< per task, Slurm's [D-]HH:MM:SS
  std::string partition;     ///< empty: the cluster's default
  int mem_mb = 0;            ///< per task; 0: the cluster's default
  std::string arthro;        ///< the arthro the jobs run; empty: this one
};

/// Writes OUT/sweep.sbatch, OUT/merge.sbatch and OUT/submit.sh (submits both, the merge after
/// every array task ended; it refuses to merge while a shard is missing). Inputs are checked first (study config, table header, values).
int run_sweep_slurm(const SlurmOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
