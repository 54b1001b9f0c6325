#pragma once
// The equilibrium model's validation scenes (sim/validation.h runs them beside the engine's):
// small joints built from a JointSpec whose equilibrium has a closed form, solved by the real
// model (sim/equilibrium.h) and compared with that form for the parameters used.
//   sphere-layer      a rigid sphere pressed into an elastic layer: force against indentation
//                     (elastic foundation, linear and nonlinear law)
//   ligament-curve    a block hanging on a Blankevoort ligament: strain against load
//   torsion-pendulum  a pendulum on a torsion spring under gravity: the balance angle
//   cylinder-groove   a cylinder in a congruent groove swept 0-140 deg by the servo: the
//                     axis and valgus-varus stay put
//   ball-socket       a ball pressed into a congruent socket turned 0-140 deg: the centre of
//                     rotation stays at the socket's centre
//   hinge-agreement   the cylinder-groove hinge swept in both models, the dynamic one with the
//                     elastic-foundation contact: its poses against the equilibrium's
#include <map>
#include <string>
#include <vector>

#include "common/progress.h"
#include "sim/validation.h"

namespace arthro::sim {

const std::vector<std::string>& equilibrium_scene_names();
bool is_equilibrium_scene(const std::string& scene);
/// The scene's keys (defaults and ranges), the equilibrium solver's among them.
std::vector<SceneParameter> equilibrium_scene_parameters(const std::string& scene);
/// Runs a scene with its resolved parameters (every key present); ProcessError when a pose
/// does not converge.
SceneResult run_equilibrium_scene(const std::string& scene, const std::map<std::string, std::vector<double>>& parameters, Progress& progress);

}  // namespace arthro::sim
