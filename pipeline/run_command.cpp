#include "pipeline/run_command.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/number_text.h"
#include "common/read_file.h"
#include "common/sha256.h"
#include "common/version.h"
#include "pipeline/config.h"
#include "pipeline/implant_commands.h"
#include "pipeline/implant_config.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/joint_adapt.h"
#include "pipeline/joint_commands.h"
#include "pipeline/joint_config.h"
#include "pipeline/mesh_commands.h"
#include "pipeline/optimize_commands.h"
#include "pipeline/sensitivity_command.h"
#include "pipeline/report.h"
#include "pipeline/run_config.h"
#include "pipeline/internal/run_report.h"

namespace arthro::pipeline {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct StageDef {
  std::string name, dir;
};

const std::vector<StageDef>& stage_defs() {
  static const std::vector<StageDef> defs = {{"reconstruct", "01-reconstruct"}, {"joint", "02-joint"},   {"native", "03-native"},
                                             {"optimize", "04-optimize"},       {"sensitivity", "05-sensitivity"},
                                             {"export", "06-export"},           {"report", "07-report"}};
  return defs;
}

std::string key_of(const std::vector<std::string>& parts) {
  Sha256 h;
  h.update(std::string("arthro ") + kVersion + "\n");
  for (const auto& p : parts) h.update(std::to_string(p.size()) + ":" + p + "\n");
  return h.hex();
}

// Everything the stages read, checked before anything is written.
struct Plan {
  PipelineConfig config;
  fs::path config_file, out;
  sim::JointSpec spec;                 ///< the native spec as written
  std::vector<std::string> sets;       ///< its scanned bones' meshes replaced by the reconstructed ones
  /// With scans.adapt: the spec as written (the template); config.study.joint is then the spec
  /// the joint stage adapts onto the reconstructed bones (02-joint/patient.yaml), and `sets` is
  /// empty.
  fs::path template_joint;
  std::map<std::string, std::string> key;
  std::map<std::string, json> inputs;  ///< per stage: file -> sha256
};

// The hash of a file the config names; InputError naming the config and key when it cannot be read.
std::string hash_input(const fs::path& file, const PipelineConfig& c, const std::string& key) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(c.file, "key " + key, file.string() + " does not exist or is not a file");
  return sha256_file(file);
}

fs::path stage_dir(const Plan& p, const std::string& name) {
  for (const auto& d : stage_defs())
    if (d.name == name) return p.out / d.dir;
  throw InputError("no stage called '" + name + "'");
}

bool enabled(const Plan& p, const std::string& name) { return name != "sensitivity" || p.config.sensitivity; }

// The config sections a stage reads (its key covers them), as written in the config.
json stage_config(const Plan& p, const std::string& name) {
  static const std::map<std::string, std::vector<std::string>> sections = {
      {"reconstruct", {"scans"}},        {"joint", {"joint", "model", "scans"}},         {"native", {"joint", "model"}},
      {"optimize", {"implant", "optimize", "cost"}}, {"sensitivity", {"implant", "cost", "sensitivity"}},
      {"export", {"export"}},            {"report", {"report"}}};
  json out = {{"file", p.config_file.string()}};
  for (const auto& s : sections.at(name)) out[s] = p.config.sections.at(s);
  if (name == "native") out["cost.laxity_load_N"] = p.config.study.objective.laxity_load_N;
  return out;
}

Plan make_plan(const RunOptions& o) {
  Plan p;
  p.config_file = o.config;
  p.out = o.out;
  p.config = read_pipeline_config(o.config);
  const PipelineConfig& c = p.config;
  const std::string joint_hash = hash_input(c.study.joint, c, "joint");
  p.spec = load_joint_spec(c.study.joint);

  // Reconstruction: the config file, each scan and reference.
  json rin = json::object();
  std::vector<std::string> rparts{"reconstruct", c.sections.at("scans")};
  if (!c.reconstruct_config.empty()) {
    mesh::ScanToSurfaceConfig check;
    load_config(c.reconstruct_config, check);
    rin[c.reconstruct_config.string()] = hash_input(c.reconstruct_config, c, "scans.config");
    rparts.push_back(rin[c.reconstruct_config.string()]);
  }
  const fs::path spec_dir = fs::absolute(c.study.joint).parent_path();
  for (const ScanInput& s : c.scans) {
    if (std::none_of(p.spec.anatomy.bones.begin(), p.spec.anatomy.bones.end(), [&](const auto& b) { return b.name == s.bone; }))
      throw InputError(c.file, "key scans.bones", "'" + s.bone + "' is not a bone of " + c.study.joint.string());
    for (const fs::path& f : {s.scan, s.reference}) {
      if (f.empty()) continue;
      rin[f.string()] = hash_input(f, c, "scans.bones");
      rparts.push_back(rin[f.string()]);
    }
    const fs::path mesh = fs::absolute(p.out) / "01-reconstruct" / (s.bone + ".stl");
    p.sets.push_back("bones." + s.bone + ".mesh=" + fs::relative(mesh, spec_dir).string());
  }
  p.key["reconstruct"] = key_of(rparts);
  p.inputs["reconstruct"] = rin;

  // The joint: its spec and the meshes of the bones not rebuilt from scans.
  json jin = json::object();
  std::vector<std::string> jparts{"joint", p.key["reconstruct"], c.sections.at("joint"), c.sections.at("model")};
  jin[c.study.joint.string()] = joint_hash;
  jparts.push_back(jin[c.study.joint.string()]);
  for (const auto& b : p.spec.anatomy.bones) {
    if (std::any_of(c.scans.begin(), c.scans.end(), [&](const ScanInput& s) { return s.bone == b.name; })) continue;
    jin[b.mesh_file.string()] = sha256_file(b.mesh_file);
    jparts.push_back(jin[b.mesh_file.string()]);
  }
  // A fitted articular surface's parameters, wherever the bone came from.
  for (const auto& b : p.spec.anatomy.bones)
    if (!b.articular_surface.file.empty()) {
      jin[b.articular_surface.file.string()] = sha256_file(b.articular_surface.file);
      jparts.push_back(jin[b.articular_surface.file.string()]);
    }
  if (c.adapt) {
    std::string missing;
    for (const auto& b : p.spec.anatomy.bones)
      if (std::none_of(c.scans.begin(), c.scans.end(), [&](const ScanInput& s) { return s.bone == b.name; })) missing += (missing.empty() ? "" : ", ") + b.name;
    if (!missing.empty()) throw InputError(c.file, "key scans.adapt", "adapting the joint onto another patient needs every bone of " + c.study.joint.string() + " scanned; not scanned: " + missing);
    jparts.push_back("adapt");
  }
  // The reconstructed meshes enter through the reconstruction's key, not their path: a run
  // folder moved elsewhere keeps its cache.
  p.key["joint"] = key_of(jparts);
  p.inputs["joint"] = jin;
  // The native joint is measured at the study's laxity load (and the implanted one at the same).
  std::vector<std::string> nparts{"native", p.key["joint"], number_text(c.study.objective.laxity_load_N)};
  if (c.both_models) nparts.push_back("both models");
  p.key["native"] = key_of(nparts);

  json oin = json::object();
  std::vector<std::string> oparts{"optimize", p.key["joint"], c.sections.at("implant"), c.sections.at("optimize"), c.sections.at("cost")};
  if (c.study.start != "fit" && c.study.start != "defaults") {
    oin[c.study.start] = hash_input(c.study.start, c, "implant.start");
    read_implant_parameters(c.study.start);
    oparts.push_back(oin[c.study.start]);
  }
  p.key["optimize"] = key_of(oparts);
  p.inputs["optimize"] = oin;

  json sin = json::object();
  std::vector<std::string> sparts{"sensitivity", p.key["optimize"], c.sections.at("sensitivity")};
  if (!c.study.nominal.empty()) {
    sin[c.study.nominal] = hash_input(c.study.nominal, c, "sensitivity.nominal");
    read_implant_parameters(c.study.nominal);
    sparts.push_back(sin[c.study.nominal]);
  }
  p.key["sensitivity"] = key_of(sparts);
  p.inputs["sensitivity"] = sin;

  resolve_profile(c.profile);
  p.key["export"] = key_of({"export", p.key["optimize"], c.sections.at("export")});
  p.key["report"] = key_of({"report", p.key["reconstruct"], p.key["native"], p.key["optimize"], c.sensitivity ? p.key["sensitivity"] : "off",
                            p.key["export"], c.sections.at("report")});
  if (p.config.adapt) {
    p.template_joint = p.config.study.joint;
    p.config.study.joint = fs::absolute(p.out) / "02-joint" / "patient.yaml";
    p.sets.clear();
  }
  return p;
}

// --- the stages --------------------------------------------------------------------------

json stage_reconstruct(const Plan& p, const fs::path& dir, Verbosity v) {
  json bones = json::object();
  for (const ScanInput& s : p.config.scans) {
    ReconstructOptions r;
    r.scan = s.scan.string();
    r.out = (dir / (s.bone + ".stl")).string();
    r.config = p.config.reconstruct_config.string();
    r.units = s.units;
    r.target_faces = s.target_faces;
    r.json_path = (dir / (s.bone + ".json")).string();
    run_reconstruct(r, v);
    json entry = {{"mesh", s.bone + ".stl"}, {"report", s.bone + ".json"}};
    if (!s.reference.empty()) {
      MetricsOptions m;
      m.mesh = r.out;
      m.reference = s.reference.string();
      m.json_path = (dir / (s.bone + "_accuracy.json")).string();
      run_metrics(m, Verbosity::quiet);
      entry["accuracy"] = s.bone + "_accuracy.json";
    }
    bones[s.bone] = entry;
  }
  return {{"bones", bones}};
}

// The joint (its scanned bones' meshes replaced) through a protocol with `model` into DIR/NAME,
// with a summary NAME.json beside it.
void simulate(const Plan& p, const std::string& protocol, const fs::path& dir, const std::string& name, const std::vector<std::string>& extra_sets,
              Verbosity v, sim::JointModel model) {
  SimulateOptions s;
  s.spec = p.config.study.joint.string();
  s.protocol = protocol;
  s.out_dir = (dir / name).string();
  s.sets = p.sets;
  s.sets.insert(s.sets.end(), extra_sets.begin(), extra_sets.end());
  s.model = sim::joint_model_name(model);
  s.json_path = (dir / (name + ".json")).string();
  run_simulate(s, v);
}

json stage_joint(const Plan& p, const fs::path& dir, Verbosity v) {
  json outputs = json::object();
  if (!p.template_joint.empty()) {
    // Another patient's bones: the template carried onto them, written where the plan reads it.
    AdaptOptions a;
    a.template_spec = p.template_joint.string();
    for (const ScanInput& s : p.config.scans) a.bones.push_back(s.bone + "=" + (stage_dir(p, "reconstruct") / (s.bone + ".stl")).string());
    a.out = p.config.study.joint.string();
    a.json_path = (dir / "adapt.json").string();
    run_joint_adapt(a, v);
    outputs["adapt"] = "adapt.json";
    outputs["patient_spec"] = "patient.yaml";
  }
  simulate(p, "settle", dir, "settle", {}, v, p.config.study.model);
  const sim::JointSpec spec = load_joint_spec(p.config.study.joint, p.sets);
  json bones = json::object();
  for (const auto& b : spec.anatomy.bones) bones[b.name] = {{"mesh", b.mesh_file.string()}, {"sha256", sha256_file(b.mesh_file)}};
  write_json((dir / "joint.json").string(), {{"spec", p.config.study.joint.string()}, {"sets", p.sets}, {"bones", bones}});
  outputs["joint"] = "joint.json";
  outputs["settle"] = "settle";
  return outputs;
}

json stage_native(const Plan& p, const fs::path& dir, Verbosity v) {
  // The laxity protocol: its unloaded run is the passive sweep, its loaded ones the laxity, at
  // the study's load (the implanted joint is measured at the same one).
  const std::vector<std::string> load = {"protocols.laxity.loads_N=[" + number_text(p.config.study.objective.laxity_load_N) + "]"};
  simulate(p, "laxity", dir, "recording", load, v, p.config.study.model);
  AnalyzeOptions a;
  a.dir = (dir / "recording").string();
  a.json_path = (dir / "analysis.json").string();
  a.plots_dir = dir.string();
  run_analyze(a, v);
  json out = {{"recording", "recording"}, {"analysis", "analysis.json"}};
  if (p.config.both_models) {
    // The same protocol with the other model, for the report's side-by-side table (its plots
    // stay out: the report draws the study model's).
    const sim::JointModel other = p.config.study.model == sim::JointModel::equilibrium ? sim::JointModel::dynamic : sim::JointModel::equilibrium;
    const std::string name = sim::joint_model_name(other);
    simulate(p, "laxity", dir, "recording_" + name, load, v, other);
    AnalyzeOptions b;
    b.dir = (dir / ("recording_" + name)).string();
    b.json_path = (dir / ("analysis_" + name + ".json")).string();
    b.no_plots = true;
    run_analyze(b, v);
    out["beside"] = {{"model", name}, {"recording", "recording_" + name}, {"analysis", "analysis_" + name + ".json"}};
  }
  return out;
}

StudyConfig study_of(const Plan& p) {
  StudyConfig study = p.config.study;
  study.joint_sets = p.sets;
  // The study's hash covers the sections it reads, not the pipeline's others (export, report).
  study.text = p.config.sections.at("joint") + p.config.sections.at("model") + p.config.sections.at("implant") + p.config.sections.at("optimize") + p.config.sections.at("cost") +
               p.config.sections.at("sensitivity");
  return study;
}

json stage_optimize(const Plan& p, const fs::path& dir, Verbosity v) {
  OptimizeOptions o;
  o.config = p.config_file.string();
  o.out = dir.string();
  run_optimize_study(study_of(p), o, v);
  return {{"report", "optimize.json"}, {"parameters", "best.yaml"}};
}

json stage_sensitivity(const Plan& p, const fs::path& dir, Verbosity v) {
  StudyConfig study = study_of(p);
  // Local sensitivities are taken at the optimum unless the study names another point.
  if (study.nominal.empty()) study.nominal = (stage_dir(p, "optimize") / "best.yaml").string();
  SensitivityOptions o;
  o.config = p.config_file.string();
  o.out = dir.string();
  run_sensitivity_study(study, o, v);
  return {{"report", "sensitivity.json"}};
}

json stage_export(const Plan& p, const fs::path& dir, Verbosity v) {
  const fs::path opt = stage_dir(p, "optimize");
  json files = json::object();
  for (const std::string& format : p.config.formats) {
    ImplantMakeOptions m;
    m.params = (opt / "best.yaml").string();
    m.out = (dir / ("implant." + format)).string();
    m.edge_mm = p.config.study.final_edge_mm;
    m.profile = p.config.profile;
    m.json_path = (dir / ("implant_" + format + ".json")).string();
    run_implant_make(m, v);
    files["implant_" + format] = "implant." + format;
  }
  RepairOptions r;
  r.in = (opt / "implanted_bone.stl").string();
  r.out = (dir / "implanted_bone.stl").string();
  r.json_path = (dir / "implanted_bone.json").string();
  run_repair(r, v);
  files["implanted_bone"] = "implanted_bone.stl";
  return files;
}

using StageFn = std::function<json(const Plan&, const fs::path&, Verbosity)>;

StageFn stage_fn(const std::string& name, const json& summaries) {
  if (name == "reconstruct") return stage_reconstruct;
  if (name == "joint") return stage_joint;
  if (name == "native") return stage_native;
  if (name == "optimize") return stage_optimize;
  if (name == "sensitivity") return stage_sensitivity;
  if (name == "export") return stage_export;
  return [&summaries](const Plan& p, const fs::path& dir, Verbosity) {
    RunReportInputs in{p.config, p.config_file, p.out, dir, summaries, p.sets};
    return write_run_report(in);
  };
}

// --- stage bookkeeping -------------------------------------------------------------------

json read_stage_json(const fs::path& dir) {
  const fs::path f = dir / "stage.json";
  if (!fs::exists(f)) return nullptr;
  try {
    return json::parse(read_file(f, "stage record"));
  } catch (const std::exception&) {
    return nullptr;  // not ours or damaged: the stage runs again
  }
}

bool cached(const Plan& p, const std::string& name) {
  const json s = read_stage_json(stage_dir(p, name));
  return s.is_object() && s.value("status", "") == "ok" && s.value("key", "") == p.key.at(name);
}

void say(Verbosity v, const std::string& text) {
  if (v != Verbosity::quiet) std::fprintf(stderr, "%s\n", text.c_str());
}

}  // namespace

const std::vector<std::string>& stage_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& d : stage_defs()) n.push_back(d.name);
    return n;
  }();
  return names;
}

int run_pipeline(const RunOptions& o, Verbosity verbosity) {
  if (o.out.empty()) throw InputError("--out: an output folder is required");
  if (!o.from.empty() && !o.only.empty()) throw InputError("--from and --only exclude each other");
  for (const std::string* s : {&o.from, &o.only})
    if (!s->empty() && std::find(stage_names().begin(), stage_names().end(), *s) == stage_names().end()) {
      const std::string near = nearest_key(*s, stage_names());
      throw InputError("no stage called '" + *s + "'" + (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                       "; stages: reconstruct, joint, native, optimize, sensitivity, export, report");
    }
  std::error_code ec;
  if (fs::exists(o.out, ec) && !fs::is_directory(o.out, ec)) throw InputError(o.out, "", "--out exists and is not a folder");
  const fs::path parent = fs::absolute(o.out).parent_path();
  if (!fs::is_directory(parent, ec)) throw InputError(o.out, "", "--out: the parent folder does not exist");
  const Plan plan = make_plan(o);
  const std::string& chosen = o.only.empty() ? o.from : o.only;
  if (!chosen.empty() && !enabled(plan, chosen)) throw InputError("--" + std::string(o.only.empty() ? "from" : "only") + " " + chosen + ": the stage is off (stages.sensitivity)");

  const auto& names = stage_names();
  const auto index = [&](const std::string& n) { return std::find(names.begin(), names.end(), n) - names.begin(); };
  if (!o.only.empty())
    for (const auto& n : names) {
      if (index(n) >= index(o.only)) break;
      if (enabled(plan, n) && !cached(plan, n))
        throw InputError("--only " + o.only + ": stage '" + n + "' (" + stage_dir(plan, n).string() +
                         ") is missing or out of date; run without --only first");
    }

  fs::create_directories(plan.out);
  json summaries = json::object();
  json run_report = {{"command", "run"}, {"arthro_version", kVersion}, {"config", o.config}, {"out", o.out}, {"stages", json::array()}};
  for (const auto& name : names) {
    const fs::path dir = stage_dir(plan, name);
    if (!enabled(plan, name)) {
      run_report["stages"].push_back({{"stage", name}, {"status", "off"}});
      continue;
    }
    if (!o.only.empty() && name != o.only) {
      if (index(name) < index(o.only)) summaries[name] = read_stage_json(dir);
      continue;
    }
    const bool forced = o.force || (!o.only.empty() && name == o.only) || (!o.from.empty() && index(name) >= index(o.from));
    if (!forced && cached(plan, name)) {
      summaries[name] = read_stage_json(dir);
      run_report["stages"].push_back({{"stage", name}, {"status", "cached"}, {"seconds", summaries[name].value("seconds", 0.0)}});
      say(verbosity, dir.filename().string() + ": cached");
      continue;
    }
    // A stage that ran for another key, or is forced, starts from an empty folder; a failed or
    // interrupted run of the same key keeps its files (optimize and sensitivity resume from them).
    const json previous = read_stage_json(dir);
    if (forced || !previous.is_object() || previous.value("key", "") != plan.key.at(name)) fs::remove_all(dir);
    fs::create_directories(dir);
    remove_stale_temporaries(dir);
    json record = {{"stage", name},
                   {"key", plan.key.at(name)},
                   {"arthro_version", kVersion},
                   {"config", stage_config(plan, name)},
                   {"inputs", plan.inputs.count(name) ? plan.inputs.at(name) : json::object()},
                   {"status", "running"}};
    write_json((dir / "stage.json").string(), record);
    say(verbosity, dir.filename().string() + ": running");
    const auto t0 = std::chrono::steady_clock::now();
    try {
      record["outputs"] = stage_fn(name, summaries)(plan, dir, verbosity);
    } catch (const std::exception& e) {
      record["status"] = "failed";
      record["error"] = e.what();
      record["seconds"] = round_to(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 3);
      write_json((dir / "stage.json").string(), record);
      std::fprintf(stderr, "arthro run: stage %s failed (%s); earlier stages are kept and the next run resumes here\n", dir.filename().string().c_str(),
                   (dir / "stage.json").string().c_str());
      throw;
    }
    record["status"] = "ok";
    record["seconds"] = round_to(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 3);
    write_json((dir / "stage.json").string(), record);
    summaries[name] = record;
    run_report["stages"].push_back({{"stage", name}, {"status", "ran"}, {"seconds", record["seconds"]}});
    say(verbosity, dir.filename().string() + ": done in " + number_text(record["seconds"].get<double>()) + " s");
  }
  if (!o.json_path.empty()) write_json(o.json_path, run_report);
  return 0;
}

}  // namespace arthro::pipeline
