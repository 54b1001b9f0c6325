#include "sim/world.h"

#include <cmath>

#include "common/error.h"

namespace arthro::sim {

Recording simulate(const Model& model, const RunOptions& options, Progress& progress) {
  if (!(options.duration_s >= 0.0) || !std::isfinite(options.duration_s)) throw InputError("duration_s = " + std::to_string(options.duration_s) + " must be >= 0");
  if (options.record_every < 1) throw InputError("record_every = " + std::to_string(options.record_every) + " must be >= 1");
  World world(model);
  Recording rec;
  for (const auto& b : model.bodies) rec.body_names.push_back(b.name);
  for (const auto& t : model.tissues) rec.tissue_names.push_back(t.name);
  rec.time_step_s = model.solver.time_step_s;

  const long steps = std::lround(options.duration_s / model.solver.time_step_s);
  auto step = progress.step("simulate");
  auto keep = [&](const State& s) {
    rec.frames.push_back(s);
    if (!options.record_nodes)
      for (auto& t : rec.frames.back().tissues) t.p_W_nodes.clear();
  };
  keep(world.state());
  for (long i = 1; i <= steps; ++i) {
    world.step();
    if (i % options.record_every == 0 || i == steps) keep(world.state());
    if (i % 1000 == 0) step.update(static_cast<double>(i) / steps);
  }
  return rec;
}

}  // namespace arthro::sim
