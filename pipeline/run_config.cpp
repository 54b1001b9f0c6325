#include "pipeline/run_config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>

#include "common/error.h"
#include "common/read_file.h"
#include "export/process_profile.h"
#include "pipeline/internal/yaml_reader.h"

namespace arthro::pipeline {

namespace {

using internal::Reader;

const std::vector<std::string> kPipelineSections = {"scans", "stages", "export", "report"};
const std::vector<std::string> kAllSections = {"joint", "model", "scans", "stages", "implant", "optimize", "cost", "sensitivity", "export", "report"};

void read_scans(Reader top, PipelineConfig& c, const std::filesystem::path& base) {
  Reader scans = top.child("scans");
  const std::string config = scans.text("config", "");
  if (!config.empty()) c.reconstruct_config = base / config;
  c.adapt = scans.boolean("adapt", c.adapt);
  for (const YAML::Node& item : scans.list("bones")) {
    Reader b(item, c.file, "scans.bones");
    ScanInput in;
    in.bone = b.required_text("bone");
    in.scan = base / b.required_text("scan");
    in.units = b.text("units", in.units);
    if (in.units != "mm" && in.units != "m" && in.units != "in") b.fail(b.raw("units"), "units", "expected mm, m or in, got '" + in.units + "'");
    const std::string reference = b.text("reference", "");
    if (!reference.empty()) in.reference = base / reference;
    in.target_faces = b.integer("target_faces", -1, -1, 100000000);
    b.done();
    for (const auto& other : c.scans)
      if (other.bone == in.bone) b.fail(b.raw("bone"), "bone", "'" + in.bone + "' is scanned twice");
    c.scans.push_back(std::move(in));
  }
  scans.done();
}

PipelineConfig parse(const YAML::Node& root, const std::string& text, const std::string& name, const std::filesystem::path& base) {
  PipelineConfig c;
  c.file = name;
  c.study = parse_study_config(text, name, base, kPipelineSections);
  Reader top(root, name, "");
  read_scans(top, c, base);
  {
    Reader stages = top.child("stages");
    c.sensitivity = stages.boolean("sensitivity", c.sensitivity);
    c.both_models = stages.boolean("both_models", c.both_models);
    stages.done();
  }
  {
    Reader ex = top.child("export");
    c.profile.name = ex.text("profile", c.profile.name);
    std::vector<std::string> names;
    for (const auto& p : exporter::process_profiles()) names.push_back(p.name);
    if (std::find(names.begin(), names.end(), c.profile.name) == names.end()) {
      const std::string near = nearest_key(c.profile.name, names);
      ex.fail(ex.raw("profile"), "profile", "unknown process profile '" + c.profile.name + "'" + (near.empty() ? "" : " (did you mean '" + near + "'?)"));
    }
    c.profile.min_wall_mm = ex.number("min_wall_mm", 0, 0, 100);
    c.profile.min_feature_mm = ex.number("min_feature_mm", 0, 0, 100);
    c.profile.layer_mm = ex.number("layer_mm", 0, 0, 10);
    if (ex.has("formats")) {
      c.formats = ex.names("formats");
      if (c.formats.empty()) ex.fail(ex.raw("formats"), "formats", "expected at least one of stl, 3mf");
      for (const auto& f : c.formats)
        if (f != "stl" && f != "3mf") ex.fail(ex.raw("formats"), "formats", "'" + f + "' is not a format: expected stl or 3mf");
    }
    ex.done();
  }
  {
    Reader report = top.child("report");
    c.playback_frames = report.integer("playback_frames", c.playback_frames, 2, 2000);
    report.done();
  }
  for (const auto& s : kAllSections) c.sections[s] = root[s] ? YAML::Dump(root[s]) : std::string("~");
  return c;
}

}  // namespace

PipelineConfig parse_pipeline_config(const std::string& text, const std::string& name, const std::filesystem::path& base) {
  const YAML::Node root = internal::load_yaml(text, name);
  if (!root || root.IsNull()) throw InputError(name, "line 1", "empty pipeline config: expected at least 'joint:'");
  return internal::guard_yaml(name, [&] { return parse(root, text, name, base); });
}

PipelineConfig read_pipeline_config(const std::filesystem::path& file) {
  return parse_pipeline_config(read_file(file, "pipeline config"), file.string(), file.parent_path());
}

std::string pipeline_defaults_yaml() {
  const PipelineConfig c;
  std::string y = "# arthro run: the pipeline's own sections (the study sections follow)\n";
  y += "scans:\n";
  y += "  config: \"\"                       # reconstruct config file (arthro config defaults); empty: the defaults\n";
  y += "  bones: []                        # [{bone: NAME, scan: FILE, units: mm, reference: FILE, target_faces: N}]: bones rebuilt from scans (their mesh replaces the joint spec's; reference: the true surface, for the accuracy)\n";
  y += "  adapt: false                     # the scans are another patient's: the joint spec is carried onto the rebuilt bones (arthro joint adapt; every bone scanned) instead of keeping its landmarks under new meshes\n";
  y += "stages:\n";
  y += "  sensitivity: false               # run the sensitivity stage (the study's sensitivity section)\n";
  y += "  both_models: false               # the native joint simulated with the other joint model too, shown beside the study's model in the report\n";
  y += "export:\n";
  y += "  profile: " + c.profile.name + "           # process profile the printable implant is checked against\n";
  y += "  min_wall_mm: 0                   # override the profile's minimum wall (0: the profile's)\n";
  y += "  min_feature_mm: 0                # override the profile's minimum feature (0: the profile's)\n";
  y += "  layer_mm: 0                      # override the profile's layer (0: the profile's)\n";
  y += "  formats: [stl, 3mf]              # printable implant files written\n";
  y += "report:\n";
  y += "  playback_frames: " + std::to_string(c.playback_frames) + "              # frames of each simulated motion in the report's 3D view\n";
  return y;
}

}  // namespace arthro::pipeline
