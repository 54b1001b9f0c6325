// `arthro sweep`, `sweep merge` and `sweep slurm` on the sample elbow: a parameter table run
// locally, in shards that merge to the same bytes, and as a job array on a private
// single-node Slurm cluster (Debian slurm-wlm, started by the test) whose merged result equals
// the local run's.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "support/cli_test.h"

namespace arthro::test {
namespace {

// Three variants of the fitted implant on the sample joint.
void write_inputs(const TempDir& dir) {
  write_text(dir / "study.yaml", "joint: " + sample_file("joint.yaml") + "\nimplant:\n  start: fit\n  edge_mm: 1.5\n");
  write_text(dir / "table.csv", "name,axis_offset_y_mm,capitellum_sagittal_radius_mm\nnear,0,11.5\nproximal,0.5,11.5\nlarge,-0.5,12.5\n");
}

std::string inputs(const TempDir& dir) { return (dir / "study.yaml").string() + " " + (dir / "table.csv").string(); }

TEST(SweepCli, a_table_run_whole_and_in_shards_merges_to_the_same_bytes) {
  TempDir dir;
  write_inputs(dir);
  const Result whole = arthro("sweep " + inputs(dir) + " --out " + (dir / "whole").string() + " -q");
  ASSERT_EQ(whole.code, 0) << whole.out;
  const std::string csv = read_bytes(dir / "whole/sweep.csv");
  EXPECT_EQ(csv.rfind("name,status,axis_offset_y_mm,capitellum_sagittal_radius_mm,cost,cor_rms_mm,", 0), 0u) << csv;
  for (const char* row : {"\nnear,ok,0,11.5,", "\nproximal,ok,0.5,11.5,", "\nlarge,ok,-0.5,12.5,"}) EXPECT_NE(csv.find(row), std::string::npos) << row;
  for (const char* shard : {"1/2", "2/2"})
    ASSERT_EQ(arthro("sweep " + inputs(dir) + " --shard " + shard + " --out " + (dir / ("s" + std::string(1, shard[0]))).string() + " -q").code, 0);
  EXPECT_FALSE(fs::exists(dir / "s1/sweep.csv"));  // a shard alone is not the sweep
  const Result merged = arthro("sweep merge " + inputs(dir) + " " + (dir / "s1").string() + " " + (dir / "s2").string() + " --out " + (dir / "m").string() + " -q");
  ASSERT_EQ(merged.code, 0) << merged.out;
  EXPECT_EQ(read_bytes(dir / "m/sweep.csv"), csv);
  // One shard missing: the merge refuses.
  const Result partial = arthro("sweep merge " + inputs(dir) + " " + (dir / "s1").string() + " --out " + (dir / "p").string());
  EXPECT_EQ(partial.code, 2) << partial.out;
  EXPECT_NE(partial.out.find("run the missing shards first"), std::string::npos) << partial.out;
  EXPECT_FALSE(fs::exists(dir / "p"));
}

TEST(SweepCli, bad_tables_and_options_exit_2_naming_the_place_and_write_nothing) {
  TempDir dir;
  write_inputs(dir);
  write_text(dir / "bad.csv", "name,axis_ofset_y_mm\na,0\n");
  Result r = arthro("sweep " + (dir / "study.yaml").string() + " " + (dir / "bad.csv").string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("did you mean 'axis_offset_y_mm'"), std::string::npos) << r.out;
  write_text(dir / "bad.csv", "axis_offset_y_mm\n0\nnan\n");
  r = arthro("sweep " + (dir / "study.yaml").string() + " " + (dir / "bad.csv").string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("bad.csv:line 3"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "o"));
  EXPECT_EQ(arthro("sweep " + inputs(dir) + " --out " + (dir / "o").string() + " --shard 3/2").code, 2);
  EXPECT_EQ(arthro("sweep " + (dir / "study.yaml").string() + " --out " + (dir / "o").string()).code, 2);  // no table
  for (const std::string flags : {" --shards 0", " --shards 2 --time 90min", " --shards 2 --cpus-per-task 0", " --shards 2 --partition 'a b'"}) {
    r = arthro("sweep slurm " + inputs(dir) + " --out " + (dir / "c").string() + flags);
    EXPECT_EQ(r.code, 2) << flags << r.out;
  }
  EXPECT_FALSE(fs::exists(dir / "c"));
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(SweepCli, slurm_writes_an_array_a_merge_and_a_submit_script) {
  TempDir dir;
  write_inputs(dir);
  const Result r = arthro("sweep slurm " + inputs(dir) + " --out " + (dir / "c").string() + " --shards 5 --time 1-00:00:00 --partition long --mem-mb 4000");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string array = read_bytes(dir / "c/sweep.sbatch"), merge = read_bytes(dir / "c/merge.sbatch");
  for (const char* line : {"#SBATCH --array=1-5", "#SBATCH --time=1-00:00:00", "#SBATCH --partition=long", "#SBATCH --mem=4000M", "--shard \"$SLURM_ARRAY_TASK_ID/5\""})
    EXPECT_NE(array.find(line), std::string::npos) << line << "\n" << array;
  EXPECT_NE(merge.find(" sweep merge "), std::string::npos) << merge;
  // The jobs run arthro as it was started here: through its launcher, not arthro-core itself.
  EXPECT_NE(array.find(ARTHRO_BINARY), std::string::npos) << array;
  EXPECT_EQ(array.find("arthro-core"), std::string::npos) << array;
  EXPECT_NE(read_bytes(dir / "c/submit.sh").find("--dependency=afterany:"), std::string::npos);
  // Without a table: the study's sensitivity study, in shards.
  ASSERT_EQ(arthro("sweep slurm " + (dir / "study.yaml").string() + " --out " + (dir / "s").string() + " --shards 2 -q").code, 0);
  EXPECT_NE(read_bytes(dir / "s/sweep.sbatch").find(" sensitivity "), std::string::npos);
  EXPECT_NE(read_bytes(dir / "s/merge.sbatch").find(" sensitivity merge "), std::string::npos);
}

// Stops the private cluster however the test ends.
struct Cluster {
  fs::path dir;
  bool up = false;
  ~Cluster() {
    if (up) run_command(source_path("tests/support/slurm_cluster.sh").string() + " stop " + dir.string());
  }
};

TEST(SweepSlurm, a_job_array_on_a_single_node_slurm_merges_to_the_local_result) {
  // No skip: without root (slurmd runs as root) the test fails and says so.
  ASSERT_EQ(geteuid(), 0u) << "starting the private Slurm cluster needs root (slurmd runs as root); run this test as root, as CI does";
  TempDir dir;
  write_inputs(dir);
  ASSERT_EQ(arthro("sweep " + inputs(dir) + " --out " + (dir / "local").string() + " -q").code, 0);
  ASSERT_EQ(arthro("sweep slurm " + inputs(dir) + " --out " + (dir / "cluster").string() + " --shards 3 --cpus-per-task 1 --time 00:20:00 -q").code, 0);

  Cluster cluster{dir / "slurm"};
  fs::create_directories(cluster.dir);
  const Result start = run_command(source_path("tests/support/slurm_cluster.sh").string() + " start " + cluster.dir.string());
  ASSERT_EQ(start.code, 0) << start.out;
  cluster.up = true;
  const std::string env = "SLURM_CONF=" + (cluster.dir / "slurm.conf").string() + " ";
  const Result submit = run_command(env + "bash " + (dir / "cluster/submit.sh").string());
  ASSERT_EQ(submit.code, 0) << submit.out;
  // Wait for the array and the merge to leave the queue (at most 10 minutes).
  const Result wait = run_command(env + "bash -c 'for i in $(seq 600); do [ -z \"$(squeue -h)\" ] && exit 0; sleep 1; done; exit 1'");
  ASSERT_EQ(wait.code, 0) << "jobs still queued after 10 minutes";
  for (int task = 1; task <= 3; ++task) EXPECT_TRUE(fs::exists(dir / "cluster/shards" / std::to_string(task) / ("shard_" + std::to_string(task) + "_of_3.csv"))) << task;
  ASSERT_TRUE(fs::exists(dir / "cluster/merged/sweep.csv")) << read_bytes(dir / "cluster/logs/merge.log");
  EXPECT_EQ(read_bytes(dir / "cluster/merged/sweep.csv"), read_bytes(dir / "local/sweep.csv"));
}

}  // namespace
}  // namespace arthro::test
