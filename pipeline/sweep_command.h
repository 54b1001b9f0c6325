#pragma once
// `arthro sweep` and `arthro sweep merge`.
#include <string>
#include <vector>

#include "pipeline/display.h"

namespace arthro::pipeline {

/// `arthro sweep STUDY TABLE`: the study's implanted joint simulated at each row of a parameter
/// table (its columns are the parameters varied; the others keep the study's start), in
/// parallel, resumable, in shards; sweep.csv has one row per table row (name, status, the
/// parameters, every cost term and kinematic measure). Exit 1 when a row failed (the others
/// are written).
struct SweepOptions {
  std::string config, table, out, json_path, shard = "1/1";
  int jobs = 0;
};
int run_sweep(const SweepOptions& options, Verbosity verbosity);

struct SweepMergeOptions {
  std::string config, table, out, json_path;
  std::vector<std::string> shards;  ///< folders written by `sweep --shard i/N`
};
int run_sweep_merge(const SweepMergeOptions& options, Verbosity verbosity);

}  // namespace arthro::pipeline
