#pragma once
// The engine: steps a Model with a fixed time step. Bullet (double precision) lives behind
// this interface in sim/internal/; nothing here exposes it.
#include <memory>

#include "common/progress.h"
#include "sim/model.h"
#include "sim/state.h"

namespace arthro::sim {

namespace internal {
class BulletWorld;
}

/// One simulation of a model. Deterministic: the same model gives the same states, bit for bit.
class World {
 public:
  /// Checks the model (InputError) and builds the engine's world from it.
  explicit World(const Model& model);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const Model& model() const;
  /// The current state (time 0 before the first step).
  const State& state() const;
  /// Advances one time step. Throws ProcessError, naming the body or tissue and the time, when
  /// the state turns non-finite, the kinetic energy exceeds the limit or a tissue overstretches.
  void step();
  /// Adds a torque [N m] and a force [N] at the centre of mass, both in the world frame, to
  /// `body` for the next step only: how a controller (a servo) acts on the model.
  void apply_wrench(int body, const Eigen::Vector3d& torque_W, const Eigen::Vector3d& force_W);

 private:
  std::unique_ptr<internal::BulletWorld> impl_;
};

struct RunOptions {
  double duration_s = 1.0;
  int record_every = 1;       ///< steps between recorded frames (the first state is recorded)
  bool record_nodes = true;   ///< keep tissue node positions in the recording
};

/// Runs `model` from t = 0 for the duration, reporting progress in a step named "simulate".
Recording simulate(const Model& model, const RunOptions& options, Progress& progress);

}  // namespace arthro::sim
