// The arthro command line: parses flags, runs a stage, writes outputs and reports, and maps
// errors to the exit codes of DESIGN.md (0 ok, 1 ProcessError, 2 InputError or usage).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/file_name.h"
#include "common/read_file.h"
#include "common/version.h"
#include "export/process_profile.h"
#include "mesh/implant/family.h"
#include "mesh/mesh_io.h"
#include "mesh/metrics.h"
#include "mesh/point_cloud_io.h"
#include "mesh/scan_sim.h"
#include "mesh/scan_to_surface.h"
#include "pipeline/config.h"
#include "pipeline/display.h"
#include "pipeline/export_commands.h"
#include "pipeline/implant_commands.h"
#include "pipeline/optimize_commands.h"
#include "pipeline/sensitivity_command.h"
#include "pipeline/sweep_command.h"
#include "pipeline/study_config.h"
#include "pipeline/imaging_commands.h"
#include "pipeline/joint_adapt.h"
#include "pipeline/joint_commands.h"
#include "pipeline/mesh_commands.h"
#include "pipeline/report.h"
#include "pipeline/run_command.h"
#include "pipeline/run_config.h"
#include "pipeline/slurm_script.h"
#include "pipeline/validate_command.h"
#include "sim/validation.h"

namespace arthro::pipeline {

namespace {

using nlohmann::json;

struct GlobalOptions {
  bool quiet = false;
  bool verbose = false;
  Verbosity verbosity() const { return quiet ? Verbosity::quiet : (verbose ? Verbosity::verbose : Verbosity::normal); }
};

std::vector<std::string> unit_names() { return {"mm", "m", "in"}; }

// --profile and its overrides, the same on every command that checks printability.
void add_profile_options(CLI::App* command, ProfileOptions& profile, const std::string& what) {
  std::vector<std::string> names;
  std::string list;
  for (const auto& p : exporter::process_profiles()) {
    names.push_back(p.name);
    list += (list.empty() ? "" : ", ") + p.name;
  }
  command->add_option("--profile", profile.name, what + ": " + list)->check(CLI::IsMember(names));
  command->add_option("--min-wall-mm", profile.min_wall_mm, "override the profile's minimum wall thickness");
  command->add_option("--min-feature-mm", profile.min_feature_mm, "override the profile's minimum feature size");
  command->add_option("--layer-mm", profile.layer_mm, "override the profile's layer thickness");
}

// --out, --shard, --jobs and --json of a study whose points run in shards (sensitivity, sweep):
// `outputs` the files a whole run writes, `items` what is partitioned ("points", "rows").
void add_sharded_options(CLI::App* command, std::string& out, std::string& shard, int& jobs, std::string& json_path, const std::string& outputs,
                         const std::string& items) {
  command->add_option("--out", out, "output folder: points/, shard_I_of_N.csv, " + outputs + "; resumable");
  command->add_option("--shard", shard, "run slice i of N (i/N, 1-based; a job array's task; a deterministic partition of the " + items + ") and write its shard file")
      ->capture_default_str();
  command->add_option("--jobs", jobs, items + " simulated in parallel (0: one per core)")->capture_default_str();
  command->add_option("--json", json_path, "also write the report as JSON to FILE (- for stdout)");
}

}  // namespace

int main_cli(int argc, char** argv) {
  CLI::App app{"arthro: scan-to-implant pipeline for custom orthopaedic implants"};
  app.require_subcommand(0, 1);
  app.fallthrough();  // -q/-v/--version also after the subcommand
  GlobalOptions g;
  bool version = false;
  app.add_flag("--version", version, "print the version and exit");
  app.add_flag("-q,--quiet", g.quiet, "print only errors on stderr");
  app.add_flag("-v,--verbose", g.verbose, "also print each step's time on stderr");
  double max_input_mb = 4096;
  app.add_option("--max-input-mb", max_input_mb, "refuse an input file (or a decompressed block of one) larger than this, before allocating for it")
      ->check(CLI::Range(1.0, 1e8))
      ->capture_default_str();

  ReconstructOptions rec;
  auto* reconstruct = app.add_subcommand("reconstruct", "scanned point cloud -> closed, repaired, decimated surface mesh");
  reconstruct->add_option("SCAN", rec.scan, "point cloud: .xyz .ply .pcd .off .igs")->required();
  reconstruct->add_option("--out", rec.out, "output mesh: .stl .ply .obj .off")->required();
  reconstruct->add_option("--config", rec.config, "YAML config (see 'arthro config defaults')");
  reconstruct->add_option("--target-faces", rec.target_faces, "decimate to this many faces (overrides decimate.target_faces; 0 = no decimation target)")
      ->check(CLI::Range(0, 100000000));
  reconstruct->add_option("--method", rec.method, "reconstruction method (overrides reconstruct.method)")->check(CLI::IsMember({"poisson", "advancing_front"}));
  reconstruct->add_option("--units", rec.units, "unit of the scan's coordinates")->check(CLI::IsMember(unit_names()))->capture_default_str();
  reconstruct->add_option("--out-units", rec.out_units, "unit of the written mesh")->check(CLI::IsMember(unit_names()))->capture_default_str();
  reconstruct->add_flag("--ascii", rec.ascii, "write ASCII STL instead of binary");
  reconstruct->add_option("--json", rec.json_path, "write the report as JSON to FILE (- for stdout)");

  ScanSimOptions sim;
  auto* scan_sim = app.add_subcommand("scan-sim", "seeded simulated digitizer scan of a mesh");
  scan_sim->add_option("MESH", sim.mesh, "input mesh")->required();
  scan_sim->add_option("--out", sim.out, "output point cloud: .xyz or .ply")->required();
  scan_sim->add_option("--points", sim.points, "points in the scan, outliers included")->check(CLI::Range(10, 100000000))->capture_default_str();
  scan_sim->add_option("--noise-mm", sim.noise_mm, "Gaussian noise, standard deviation per axis [mm]")->check(CLI::Range(0.0, 100.0))->capture_default_str();
  scan_sim->add_option("--outliers", sim.outliers, "fraction of outlier points")->check(CLI::Range(0.0, 0.5))->capture_default_str();
  scan_sim->add_option("--holes", sim.holes, "missing patches")->check(CLI::Range(0, 1000))->capture_default_str();
  scan_sim->add_option("--hole-radius-mm", sim.hole_radius_mm, "radius of each missing patch [mm]")->check(CLI::Range(0.0, 1000.0))->capture_default_str();
  scan_sim->add_flag("--no-normals", sim.no_normals, "write positions only");
  scan_sim->add_option("--seed", sim.seed, "random seed")->capture_default_str();
  scan_sim->add_option("--units", sim.units, "unit of the input mesh")->check(CLI::IsMember(unit_names()))->capture_default_str();
  scan_sim->add_option("--out-units", sim.out_units, "unit of the written scan")->check(CLI::IsMember(unit_names()))->capture_default_str();

  MetricsOptions met;
  auto* metrics = app.add_subcommand("metrics", "mesh quality, topology and distance to a reference");
  metrics->add_option("MESH", met.mesh, "mesh to measure")->required();
  metrics->add_option("--reference", met.reference, "reference mesh (distances both ways) or point cloud (points to mesh)");
  metrics->add_option("--samples", met.samples, "surface samples per mesh for mesh-to-mesh distance")->check(CLI::Range(100, 100000000))->capture_default_str();
  metrics->add_option("--seed", met.seed, "seed of the surface sampling")->capture_default_str();
  metrics->add_option("--units", met.units, "unit of MESH")->check(CLI::IsMember(unit_names()))->capture_default_str();
  metrics->add_option("--reference-units", met.reference_units, "unit of the reference (default: --units)")->check(CLI::IsMember(unit_names()));
  metrics->add_option("--json", met.json_path, "write the report as JSON to FILE (- for stdout)");

  ValidateOptions val;
  auto* validate = app.add_subcommand("validate", "check the joint models against analytic solutions: the engine (mass-spring, restitution, incline, wrapping) and the equilibrium model (elastic layer, ligament curve, torsion pendulum, cylinder in a groove, ball in a socket, wrapping chains)");
  std::vector<std::string> scene_choices = sim::scene_names();
  scene_choices.push_back("all");
  validate->add_option("--scene", val.scene, "scene to run")->check(CLI::IsMember(scene_choices))->capture_default_str();
  validate->add_option("--set", val.sets, "override a scene key: key=value, or key=v1,v2 for a list key (repeatable; see --keys)");
  validate->add_flag("--keys", val.list_keys, "print the selected scenes' keys with defaults and meaning, and exit");
  validate->add_option("--json", val.json_path, "write the report as JSON to FILE (- for stdout); SVG plots go beside FILE");
  validate->add_option("--plots", val.plots_dir, "write the SVG plots into this folder (default: beside the JSON file)");

  SimulateOptions simo;
  auto* simulate = app.add_subcommand("simulate", "put a joint (spec YAML) through a protocol and record the motion");
  simulate->add_option("JOINT", simo.spec, "joint spec YAML (see docs/joint_spec.md)")->required();
  simulate->add_option("--protocol", simo.protocol, "settle, flexion-active, flexion-passive or laxity")
      ->check(CLI::IsMember({"settle", "flexion-active", "flexion-passive", "laxity"}))
      ->capture_default_str();
  simulate->add_option("--out", simo.out_dir, "recording folder (created; its parent must exist)")->required();
  simulate->add_option("--model", simo.model, "equilibrium (poses where the forces balance) or dynamic (Bullet, the thesis' method); default: the spec's model key, else dynamic")
      ->check(CLI::IsMember({"equilibrium", "dynamic"}));
  simulate->add_option("--set", simo.sets, "override a spec key: dotted.key=value, list items by name (bones.humerus.contact_faces=1000); repeatable");
  simulate->add_option("--json", simo.json_path, "write a summary report as JSON to FILE (- for stdout)");

  AnalyzeOptions ana;
  auto* analyze = app.add_subcommand("analyze", "kinematics of a recording: joint angles, COR, ROM, laxity, moment arms");
  analyze->add_option("DIR", ana.dir, "recording folder written by arthro simulate")->required();
  analyze->add_option("--json", ana.json_path, "write the report as JSON to FILE (- for stdout)");
  analyze->add_option("--plots", ana.plots_dir, "write the SVG plots into this folder (default: beside the JSON file, else DIR)");
  analyze->add_flag("--no-plots", ana.no_plots, "write no plots");
  analyze->add_option("--cor-window-deg", ana.cor_window_deg, "flexion each window-fit and helical-axis COR window spans (the four-point method spans 30 deg)")
      ->check(CLI::Range(0.5, 90.0))
      ->capture_default_str();
  analyze->add_option("--smoothing-s", ana.smoothing_s,
                      "moving-average window over the bone poses before measuring (0: raw); default: 0.05 for a dynamic-model recording, 0 for an equilibrium one (its poses are exact)")
      ->check(CLI::Range(0.0, 10.0));

  LaxityOptions lax;
  auto* laxity = app.add_subcommand("laxity", "valgus-varus deformation from three skin markers photographed before and after a load");
  laxity->add_option("BEFORE", lax.before, "photo before the load");
  laxity->add_option("AFTER", lax.after, "photo after the load");
  laxity->add_option("--markers", lax.markers, "'auto' (default), or marker points \"x,y;x,y;x,y\" given twice: for BEFORE, then AFTER (order: lateral epicondyle, medial epicondyle, styloid)");
  laxity->add_option("--marker-colour", lax.colour, "colour of the stickers")->check(CLI::IsMember({"green", "red", "blue", "bright"}))->capture_default_str();
  laxity->add_option("--hsv", lax.hsv, "custom sticker colour as an HSV box \"h,s,v:h,s,v\" (OpenCV scale: H 0-180, S and V 0-255)");
  laxity->add_option("--min-diameter-px", lax.min_diameter_px, "smallest marker diameter")->capture_default_str();
  laxity->add_option("--max-diameter-px", lax.max_diameter_px, "largest marker diameter")->capture_default_str();
  laxity->add_option("--lateral", lax.lateral, "side of the image the lateral epicondyle is on, forearm pointing down")->check(CLI::IsMember({"left", "right"}))->capture_default_str();
  laxity->add_option("--camera", lax.camera, "camera intrinsics (from camera-calibrate): marker centres are undistorted first");
  laxity->add_option("--session", lax.session, "CSV of flexion_deg (or voltage_V), before, after: a laxity-vs-flexion curve (SVG beside --json)");
  laxity->add_option("--goniometer", lax.goniometer, "goniometer calibration CSV (angle_deg, voltage_V) for a session given in volts");
  laxity->add_option("--annotate", lax.annotate_dir, "write annotated images (markers, triangle) into this folder");
  laxity->add_option("--csv", lax.csv_path, "write the results as CSV");
  laxity->add_option("--json", lax.json_path, "write the report as JSON to FILE (- for stdout)");

  CalibrateOptions cal;
  auto* calibrate = app.add_subcommand("camera-calibrate", "camera intrinsics and lens distortion from photos of a chessboard or ChArUco board");
  calibrate->add_option("IMAGES", cal.images, "photos of the board")->required();
  calibrate->add_option("--board", cal.board, "chessboard:COLSxROWS:SQUARE_MM (inner corners) or charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT")->required();
  calibrate->add_option("--out", cal.out, "camera file (OpenCV YAML)")->required();
  calibrate->add_option("--json", cal.json_path, "write the report as JSON to FILE (- for stdout)");

  GoniometerOptions gon;
  auto* goniometer = app.add_subcommand("goniometer-fit", "least-squares flexion angle vs potentiometer voltage; converts voltage logs");
  goniometer->add_option("TABLE", gon.table, "CSV with columns angle_deg, voltage_V")->required();
  goniometer->add_option("--convert", gon.convert, "CSV log with a voltage_V column to convert to angles");
  goniometer->add_option("--out", gon.out, "where to write the converted log (default: stdout)");
  goniometer->add_option("--json", gon.json_path, "write the report as JSON to FILE (- for stdout)");

  RepairOptions rep;
  auto* repair = app.add_subcommand("repair", "any mesh (a polygon soup is fine) -> verified, printable closed solid, or exit 1 saying what remains");
  repair->add_option("IN", rep.in, "mesh: .stl .ply .obj .off .vtp (and assimp formats)")->required();
  repair->add_option("--out", rep.out, "printable part: .stl (binary) .3mf .obj .ply; written only when the part is printable")->required();
  repair->add_option("--json", rep.json_path, "write the report as JSON to FILE (- for stdout)");
  repair->add_option("--units", rep.units, "unit of IN's coordinates")->check(CLI::IsMember(unit_names()))->capture_default_str();
  repair->add_option("--out-units", rep.out_units, "unit of the written coordinates")->check(CLI::IsMember(unit_names()))->capture_default_str();
  repair->add_flag("--ascii", rep.ascii, "write ASCII STL instead of binary");
  repair->add_option("--merge-tolerance-mm", rep.merge_tolerance_mm, "merge vertices closer than this")->capture_default_str();
  repair->add_option("--min-component-fraction", rep.min_component_fraction, "drop components with fewer faces than this fraction of the largest")->capture_default_str();
  repair->add_option("--shape-tolerance", rep.shape_tolerance, "flag a repair changing volume or bounding box by more than this fraction")->capture_default_str();
  repair->add_flag("--no-fill-holes", rep.no_fill_holes, "leave holes open (the part then fails verification if it has any)");
  repair->add_flag("--no-union", rep.no_union, "do not join overlapping closed components by boolean union");
  repair->add_flag("--keep-debris", rep.keep_debris, "keep components that enclose no volume after hole filling (stray facets; removed and counted by default)");
  repair->add_flag("--keep-self-intersections", rep.keep_self_intersections, "do not remove self-intersections (the part then fails verification if it has any)");
  add_profile_options(repair, rep.profile, "check against a process profile");

  auto* implant = app.add_subcommand("implant", "parametric implants: print a family's parameters, make a mesh from a parameter file");
  implant->require_subcommand(1);
  ImplantDefaultsOptions idef;
  auto* implant_defaults = implant->add_subcommand("defaults", "print a family's parameters (value, unit, lower and upper bound) as YAML");
  implant_defaults->add_option("--family", idef.family, "implant family")->check(CLI::IsMember(mesh::implant::family_names()))->capture_default_str();
  ImplantMakeOptions imake;
  auto* implant_make = implant->add_subcommand("make", "closed, manifold implant mesh from a parameter file, checked for printability");
  implant_make->add_option("PARAMS", imake.params, "parameter file (the shape `implant defaults` prints)")->required();
  implant_make->add_option("--out", imake.out, "implant mesh: .stl (binary) .3mf .obj .ply")->required();
  implant_make->add_option("--json", imake.json_path, "write the report as JSON to FILE (- for stdout)");
  implant_make->add_option("--edge-mm", imake.edge_mm, "target edge length of the mesh")->capture_default_str();
  implant_make->add_option("--out-units", imake.out_units, "unit of the written coordinates")->check(CLI::IsMember(unit_names()))->capture_default_str();
  implant_make->add_flag("--ascii", imake.ascii, "write ASCII STL instead of binary");
  add_profile_options(implant_make, imake.profile, "check against a process profile");
  implant_make->add_option("--max-overhang-deg", imake.max_overhang_deg,
                           "fail on downward surfaces flatter than this angle from the horizontal (unsupported overhangs; 0: no check)")->capture_default_str();
  implant_make->add_option("--build-direction", imake.build_direction, "the printer's up as X Y Z in the implant's frame")->expected(3)->capture_default_str();
  implant_make->add_option("--min-overhang-area-mm2", imake.min_overhang_area_mm2, "overhang regions smaller than this are reported, not failed")->capture_default_str();

  ImplantFitOptions ifit;
  auto* implant_fit = implant->add_subcommand("fit", "least-squares fit of a family to the native articular surface of the joint's proximal bone");
  implant_fit->add_option("JOINT", ifit.joint, "joint spec (YAML); the family is fitted to its proximal bone")->required();
  implant_fit->add_option("--out", ifit.out, "fitted parameter file (the shape `implant make` reads)")->required();
  implant_fit->add_option("--family", ifit.family, "implant family")->check(CLI::IsMember(mesh::implant::family_names()))->capture_default_str();
  implant_fit->add_option("--region-mm", ifit.region_mm, "bone vertices this close to the default implant's surface are fitted")->capture_default_str();
  implant_fit->add_option("--json", ifit.json_path, "write the report as JSON to FILE (- for stdout)");

  AdaptOptions adapt;
  auto* joint_cmd = app.add_subcommand("joint", "joint specs");
  joint_cmd->require_subcommand(1);
  auto* adapt_cmd = joint_cmd->add_subcommand("adapt", "carry a template joint spec onto a new patient's bones: register each bone, carry landmarks, attachments and regions, seat the forearm on its articular surfaces");
  adapt_cmd->add_option("TEMPLATE", adapt.template_spec, "the template joint spec (YAML), e.g. samples/elbow/joint.yaml")->required();
  adapt_cmd->add_option("--bone", adapt.bones, "NAME=MESH: the patient's mesh of each template bone (closed; any position and orientation)")->required();
  adapt_cmd->add_option("--out", adapt.out, "the patient's joint spec; its bone meshes are written beside it as OUT_STEM.BONE.stl")->required();
  adapt_cmd->add_option("--json", adapt.json_path, "also write the report as JSON to FILE (- for stdout): residuals, scales, every carried point");
  adapt_cmd->add_option("--units", adapt.units, "units of the patient's meshes")->check(CLI::IsMember(unit_names()))->capture_default_str();
  adapt_cmd->add_option("--side", adapt.side, "the patient's arm (default: the side that fits better; the template is mirrored for the other)")->check(CLI::IsMember({"left", "right"}));
  adapt_cmd->add_option("--max-p95-mm", adapt.max_p95_mm, "a bone whose registration leaves a 95th-percentile distance above this fails (exit 1)")->capture_default_str();
  adapt_cmd->add_option("--max-distance-mm", adapt.max_distance_mm, "... or a largest distance above this")->capture_default_str();
  adapt_cmd->add_option("--max-anisotropy", adapt.max_anisotropy,
                        "... or an affine fit whose largest axis scale is more than this times its smallest (another bone, not this one in other proportions)")
      ->capture_default_str();
  adapt_cmd->add_option("--faces", adapt.faces, "both surfaces decimated to at most this many faces for the registration")->capture_default_str();

  OptimizeOptions opt;
  auto* optimize_cmd = app.add_subcommand("optimize", "optimise implant parameters so the implanted joint's COR path and ROM match the native joint's");
  optimize_cmd->add_option("STUDY", opt.config, "study config (YAML; `arthro config defaults --study` prints every key)");
  optimize_cmd->add_option("--out", opt.out, "output folder: best.yaml, implant.stl, implanted_bone.stl, history.csv, plots, optimize.json; resumable");
  optimize_cmd->add_option("--json", opt.json_path, "also write the report as JSON to FILE (- for stdout)");
  optimize_cmd->add_option("--jobs", opt.jobs, "slsqp, mma, lbfgs: a gradient's evaluations run in parallel on this many threads (0: one per core); the history is the same whatever the number")
      ->check(CLI::Range(0, 4096))
      ->capture_default_str();
  RecoverOptions recover;
  auto* recover_cmd = optimize_cmd->add_subcommand("recover", "recovery test: a synthetic patient whose articular surface is the family member TRUTH, optimised from the defaults");
  recover_cmd->add_option("--truth", recover.truth, "parameter file of the synthetic patient's implant (`implant defaults` shape)")->required();
  recover_cmd->add_option("--out", recover.out, "output folder: recover.json, recovered.yaml, history.csv; resumable")->required();
  recover_cmd->add_option("--json", recover.json_path, "also write the report as JSON to FILE (- for stdout)");
  recover_cmd->add_option("--joint", recover.joint, "the joint whose bones the patient is built on (default: the config's joint; needed without --config)");
  recover_cmd->add_option("--config", recover.config, "study config for the optimiser, cost and free parameters (its joint key is replaced by --joint when given)");
  recover_cmd->add_option("--max-evaluations", recover.max_evaluations, "override the optimiser's evaluation budget (0: the config's)")->capture_default_str();
  recover_cmd->add_option("--free", recover.free, "parameters to recover (default: the config's free list, else all)");
  recover_cmd->add_option("--jobs", recover.jobs, "as optimize --jobs")->check(CLI::Range(0, 4096))->capture_default_str();

  SensitivityOptions sens;
  auto* sensitivity_cmd = app.add_subcommand("sensitivity", "sensitivity of the implanted joint's kinematics to the implant parameters (local, Morris, Sobol, Sobol by polynomial chaos)");
  sensitivity_cmd->add_option("STUDY", sens.config, "study config (YAML; its sensitivity section)");
  add_sharded_options(sensitivity_cmd, sens.out, sens.shard, sens.jobs, sens.json_path, "sensitivity.csv/json", "points");
  SensitivityMergeOptions merge;
  auto* merge_cmd = sensitivity_cmd->add_subcommand("merge", "combine the shard folders of one study and analyse them");
  merge_cmd->add_option("STUDY", merge.config, "the study config the shards were run with")->required();
  merge_cmd->add_option("SHARDS", merge.shards, "shard output folders")->required();
  merge_cmd->add_option("--out", merge.out, "output folder: sensitivity.csv, sensitivity.json")->required();
  merge_cmd->add_option("--json", merge.json_path, "also write the report as JSON to FILE (- for stdout)");

  SweepOptions sweep;
  auto* sweep_cmd = app.add_subcommand("sweep", "the implanted joint simulated at each row of a parameter table, on all cores or one shard; merge; Slurm arrays");
  sweep_cmd->add_option("STUDY", sweep.config, "study config (joint, implant family and start, cost)");
  sweep_cmd->add_option("TABLE", sweep.table, "CSV: header = parameter names with units (and an optional name column), one row per variant");
  add_sharded_options(sweep_cmd, sweep.out, sweep.shard, sweep.jobs, sweep.json_path, "sweep.csv (whole runs), sweep.json", "rows");
  SweepMergeOptions sweep_merge;
  auto* sweep_merge_cmd = sweep_cmd->add_subcommand("merge", "combine the shard folders of one sweep into sweep.csv");
  sweep_merge_cmd->add_option("STUDY", sweep_merge.config, "the study config the shards were run with")->required();
  sweep_merge_cmd->add_option("TABLE", sweep_merge.table, "the parameter table the shards were run with")->required();
  sweep_merge_cmd->add_option("SHARDS", sweep_merge.shards, "shard output folders")->required();
  sweep_merge_cmd->add_option("--out", sweep_merge.out, "output folder: sweep.csv, sweep.json")->required();
  sweep_merge_cmd->add_option("--json", sweep_merge.json_path, "also write the report as JSON to FILE (- for stdout)");
  SlurmOptions slurm;
  auto* slurm_cmd = sweep_cmd->add_subcommand("slurm", "write a Slurm job array (one shard per task) and a merge job for a sweep, or without TABLE for the study's sensitivity design");
  slurm_cmd->add_option("STUDY", slurm.config, "study config")->required();
  slurm_cmd->add_option("TABLE", slurm.table, "parameter table of the sweep (omit: the study's sensitivity study)");
  slurm_cmd->add_option("--out", slurm.out, "folder of sweep.sbatch, merge.sbatch, submit.sh, and of the jobs' shards/, logs/, merged/")->required();
  slurm_cmd->add_option("--shards", slurm.shards, "array tasks (shards)")->required();
  slurm_cmd->add_option("--cpus-per-task", slurm.cpus_per_task, "cores per task (the points of a shard run in parallel on them)")->capture_default_str();
  slurm_cmd->add_option("--time", slurm.time, "time limit per task, [D-]HH:MM:SS")->capture_default_str();
  slurm_cmd->add_option("--partition", slurm.partition, "Slurm partition (default: the cluster's)");
  slurm_cmd->add_option("--mem-mb", slurm.mem_mb, "memory per task in MB (0: the cluster's default)")->capture_default_str();
  slurm_cmd->add_option("--arthro", slurm.arthro, "the arthro executable the jobs run (default: this one)");

  auto* export_cmd = app.add_subcommand("export", "manufacturing output");
  export_cmd->require_subcommand(1);
  BatchOptions batch;
  auto* export_batch = export_cmd->add_subcommand("batch", "one repaired, validated part per row of a parameter table, with a manifest; resumable");
  export_batch->add_option("TABLE", batch.table, "CSV: header = parameter names with units (and an optional name column), one row per variant")->required();
  export_batch->add_option("--out", batch.out, "output folder (parts, manifest.csv, manifest.json, rows/)")->required();
  export_batch->add_option("--family", batch.family, "implant family of the table")->check(CLI::IsMember(mesh::implant::family_names()))->capture_default_str();
  export_batch->add_option("--jobs", batch.jobs, "variants made in parallel (0: one per core)")->capture_default_str();
  export_batch->add_option("--format", batch.format, "part format")->check(CLI::IsMember({"stl", "3mf", "obj", "ply"}))->capture_default_str();
  export_batch->add_option("--edge-mm", batch.edge_mm, "target edge length of the meshes")->capture_default_str();
  export_batch->add_option("--json", batch.json_path, "write a summary report as JSON to FILE (- for stdout)");
  add_profile_options(export_batch, batch.profile, "check every part against a process profile");

  RunOptions runo;
  auto* run_cmd = app.add_subcommand("run", "the whole chain, scans to printable implant and report, as cached stages in DIR/NN-stage/");
  run_cmd->add_option("PIPELINE", runo.config, "pipeline config (YAML; `arthro config defaults --pipeline` prints every key)")->required();
  run_cmd->add_option("--out", runo.out, "run folder: one folder per stage, report.html, report.json")->required();
  run_cmd->add_option("--from", runo.from, "rerun this stage and every later one (reconstruct joint native optimize sensitivity export report)");
  run_cmd->add_option("--only", runo.only, "rerun just this stage (the earlier ones must be cached)");
  run_cmd->add_flag("--force", runo.force, "rerun every stage, ignoring the cache");
  run_cmd->add_option("--json", runo.json_path, "write a summary (each stage: ran, cached or off, and its time) as JSON to FILE (- for stdout)");

  auto* config = app.add_subcommand("config", "configuration files");
  config->require_subcommand(1);
  auto* defaults = config->add_subcommand("defaults", "print every reconstruct config key (or, with --study / --pipeline, every study / pipeline key) with its default, unit and meaning");
  bool study_defaults = false, pipeline_defaults = false;
  defaults->add_flag("--study", study_defaults, "the study config of `optimize` and `sensitivity` instead");
  defaults->add_flag("--pipeline", pipeline_defaults, "the pipeline config of `run` instead (its own sections, then the study's)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  set_input_limit_bytes(static_cast<std::uint64_t>(max_input_mb * 1048576.0));
  if (version) {
    std::printf("arthro %s\n", kVersion);
    return 0;
  }
  try {
    if (*reconstruct) return run_reconstruct(rec, g.verbosity());
    if (*scan_sim) return run_scan_sim(sim, g.verbosity());
    if (*metrics) return run_metrics(met, g.verbosity());
    if (*validate) return run_validate(val, g.verbosity());
    if (*simulate) return run_simulate(simo, g.verbosity());
    if (*analyze) return run_analyze(ana, g.verbosity());
    if (*laxity) return run_laxity(lax, g.verbosity());
    if (*calibrate) return run_camera_calibrate(cal, g.verbosity());
    if (*goniometer) return run_goniometer_fit(gon, g.verbosity());
    if (*repair) return run_repair(rep, g.verbosity());
    if (*implant_defaults) return run_implant_defaults(idef);
    if (*implant_make) return run_implant_make(imake, g.verbosity());
    if (*export_batch) return run_export_batch(batch, g.verbosity());
    if (*implant_fit) return run_implant_fit(ifit, g.verbosity());
    if (*adapt_cmd) return run_joint_adapt(adapt, g.verbosity());
    if (*recover_cmd) return run_optimize_recover(recover, g.verbosity());
    if (*optimize_cmd) {
      if (opt.config.empty() || opt.out.empty()) throw InputError("optimize: give STUDY and --out (or the recover subcommand)");
      return run_optimize(opt, g.verbosity());
    }
    if (*merge_cmd) return run_sensitivity_merge(merge, g.verbosity());
    if (*sweep_merge_cmd) return run_sweep_merge(sweep_merge, g.verbosity());
    if (*slurm_cmd) return run_sweep_slurm(slurm, g.verbosity());
    if (*sweep_cmd) {
      if (sweep.config.empty() || sweep.table.empty() || sweep.out.empty()) throw InputError("sweep: give STUDY, TABLE and --out (or the merge or slurm subcommand)");
      return run_sweep(sweep, g.verbosity());
    }
    if (*sensitivity_cmd) {
      if (sens.config.empty() || sens.out.empty()) throw InputError("sensitivity: give STUDY and --out (or the merge subcommand)");
      return run_sensitivity(sens, g.verbosity());
    }
    if (*run_cmd) return run_pipeline(runo, g.verbosity());
    if (*defaults && study_defaults && pipeline_defaults) throw InputError("config defaults: give --study or --pipeline, not both");
    if (*defaults && pipeline_defaults) {
      std::fputs((pipeline_defaults_yaml() + study_defaults_yaml()).c_str(), stdout);
      return 0;
    }
    if (*defaults && study_defaults) {
      std::fputs(study_defaults_yaml().c_str(), stdout);
      return 0;
    }
    if (*defaults) {
      std::fputs(config_defaults_yaml(mesh::ScanToSurfaceConfig{}).c_str(), stdout);
      return 0;
    }
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "arthro: error: %s\n", e.what());
    return 2;
  } catch (const ProcessError& e) {
    std::fprintf(stderr, "arthro: failed: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "arthro: failed: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "arthro: internal error: %s\n", e.what());
    return 1;
  }
}

}  // namespace arthro::pipeline
