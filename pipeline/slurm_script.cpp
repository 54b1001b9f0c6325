#include "pipeline/slurm_script.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/version.h"
#include "mesh/implant/family.h"
#include "pipeline/parameter_table.h"
#include "pipeline/study_config.h"

namespace arthro::pipeline {

namespace {

namespace fs = std::filesystem;

// A word the shell reads back unchanged.
std::string shell_word(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string header(const SlurmOptions& o, const std::string& name, const std::string& log) {
  std::string h = "#!/bin/bash\n";
  h += "# Written by `arthro sweep slurm` (arthro " + std::string(kVersion) + "). Submit with submit.sh beside it.\n";
  h += "#SBATCH --job-name=" + name + "\n";
  h += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
  h += "#SBATCH --time=" + o.time + "\n";
  h += "#SBATCH --output=" + log + "\n";
  if (!o.partition.empty()) h += "#SBATCH --partition=" + o.partition + "\n";
  if (o.mem_mb > 0) h += "#SBATCH --mem=" + std::to_string(o.mem_mb) + "M\n";
  return h;
}

}  // namespace

int run_sweep_slurm(const SlurmOptions& o, Verbosity verbosity) {
  if (o.out.empty()) throw InputError("--out: a folder for the scripts is required");
  if (!(o.shards >= 1 && o.shards <= 100000)) throw InputError("--shards must be in [1, 100000], got " + std::to_string(o.shards));
  if (!(o.cpus_per_task >= 1 && o.cpus_per_task <= 1024)) throw InputError("--cpus-per-task must be in [1, 1024], got " + std::to_string(o.cpus_per_task));
  if (o.mem_mb < 0) throw InputError("--mem-mb must be >= 0, got " + std::to_string(o.mem_mb));
  if (!std::regex_match(o.time, std::regex(R"((\d+-)?\d{1,2}:\d{2}:\d{2})")))
    throw InputError("--time must be [D-]HH:MM:SS (Slurm's --time), got '" + o.time + "'");
  if (!std::regex_match(o.partition, std::regex(R"([A-Za-z0-9_.,-]*)"))) throw InputError("--partition: '" + o.partition + "' is not a partition name");
  // The inputs the jobs will read, checked now rather than on the cluster.
  const StudyConfig study = read_study_config(o.config);
  const auto& family = mesh::implant::family(study.objective.family);
  if (!o.table.empty()) read_parameter_table(o.table, family, mesh::implant::default_values(family));
  std::string arthro = o.arthro;
  // This program, by the launcher it was started through (launcher.cpp) when it was.
  const char* launcher = std::getenv("ARTHRO_LAUNCHER");
  if (arthro.empty()) arthro = launcher != nullptr && *launcher != '\0' ? std::string(launcher) : fs::read_symlink("/proc/self/exe").string();
  if (!fs::exists(arthro)) throw InputError("--arthro: " + arthro + " does not exist");
  std::error_code ec;
  if (fs::exists(o.out, ec) && !fs::is_directory(o.out, ec)) throw InputError(o.out, "", "--out exists and is not a folder");

  const fs::path out = fs::absolute(o.out);
  const std::string config = fs::absolute(o.config).string(), table = o.table.empty() ? "" : fs::absolute(o.table).string();
  const std::string n = std::to_string(o.shards);
  const bool sweep = !table.empty();
  const std::string command = sweep ? "sweep " + shell_word(config) + " " + shell_word(table) : "sensitivity " + shell_word(config);

  std::string array = header(o, sweep ? "arthro-sweep" : "arthro-sensitivity", (out / "logs" / "shard_%a.log").string());
  array += "#SBATCH --array=1-" + n + "\n";
  array += "set -euo pipefail\n";
  array += "# One shard per array task; a task that is rerun resumes from its points.\n";
  array += "exec " + shell_word(arthro) + " " + command + " --out " + shell_word((out / "shards").string()) + "/\"$SLURM_ARRAY_TASK_ID\" --shard \"$SLURM_ARRAY_TASK_ID/" + n +
           "\" --jobs \"${SLURM_CPUS_PER_TASK:-1}\" -q\n";

  std::string merge = header(o, sweep ? "arthro-sweep-merge" : "arthro-sensitivity-merge", (out / "logs" / "merge.log").string());
  merge += "set -euo pipefail\n";
  merge += "shards=()\n";
  merge += "for i in $(seq 1 " + n + "); do shards+=(" + shell_word((out / "shards").string()) + "/\"$i\"); done\n";
  const std::string merge_command = sweep ? "sweep merge " + shell_word(config) + " " + shell_word(table) : "sensitivity merge " + shell_word(config);
  merge += "exec " + shell_word(arthro) + " " + merge_command + " \"${shards[@]}\" --out " + shell_word((out / "merged").string()) + " -q\n";

  std::string submit = "#!/bin/bash\n# Submits the array and, once all its tasks ended, the merge (it refuses to merge while a shard is missing) (arthro " + std::string(kVersion) + ").\nset -euo pipefail\n";
  submit += "array=$(sbatch --parsable " + shell_word((out / "sweep.sbatch").string()) + ")\n";
  submit += "merge=$(sbatch --parsable --dependency=afterany:\"${array%%;*}\" " + shell_word((out / "merge.sbatch").string()) + ")\n";
  submit += "echo \"array job ${array%%;*}, merge job ${merge%%;*}: results in " + (out / "merged").string() + "\"\n";

  fs::create_directories(out / "logs");
  fs::create_directories(out / "shards");
  write_file_atomic(out / "sweep.sbatch", array);
  write_file_atomic(out / "merge.sbatch", merge);
  write_file_atomic(out / "submit.sh", submit);
  fs::permissions(out / "submit.sh", fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add);
  if (verbosity != Verbosity::quiet)
    std::fprintf(stderr, "wrote %s, %s and %s: run %s to submit %d array tasks and the merge\n", (out / "sweep.sbatch").c_str(), (out / "merge.sbatch").c_str(),
                 (out / "submit.sh").c_str(), (out / "submit.sh").c_str(), o.shards);
  return 0;
}

}  // namespace arthro::pipeline
