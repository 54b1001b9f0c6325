#pragma once
// What the engine advances (State) and what a run leaves behind (Recording). Plain data: the
// analysis in sim/analysis reads recordings without knowing about the engine.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace arthro::sim {

struct BodyState {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity(); ///< pose of the body frame
  Eigen::Vector3d v_W_com = Eigen::Vector3d::Zero();      ///< velocity of the centre of mass
  Eigen::Vector3d w_W = Eigen::Vector3d::Zero();          ///< angular velocity
};

struct TissueState {
  double length_m = 0.0;      ///< path length: origin, nodes, insertion
  double tension_N = 0.0;     ///< mean segment tension
  double activation = 0.0;    ///< a(t) of a muscle, 0 for ligaments
  Eigen::Vector3d f_W_origin = Eigen::Vector3d::Zero();    ///< force the tissue pulls its origin with
  Eigen::Vector3d f_W_insertion = Eigen::Vector3d::Zero(); ///< ... and its insertion with
  /// Unit direction the tissue pulls its insertion in (towards the last node or the origin),
  /// defined also when slack: the line of action for moment arms.
  Eigen::Vector3d u_W_insertion = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> p_W_nodes;                  ///< node centres
};

/// A touching contact point between two bodies (tissue nodes are not listed).
struct ContactPoint {
  int body_a = 0, body_b = 0;                        ///< indices in Model::bodies
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();     ///< midway between the two surfaces
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();    ///< from body_b towards body_a
  double penetration_m = 0.0;                        ///< overlap of the two surfaces, >= 0
  double force_N = 0.0;                              ///< normal force of the last step
};

struct State {
  double time_s = 0.0;
  std::vector<BodyState> bodies;   ///< in Model::bodies order
  std::vector<TissueState> tissues;///< in Model::tissues order
  double kinetic_energy_J = 0.0;   ///< bodies and tissue nodes
  int contacts = 0;                ///< contact points touching (distance <= 0), nodes included
  std::vector<ContactPoint> body_contacts;  ///< touching points between bodies
};

/// The states of a run, every `record_every` steps, with the names they refer to.
struct Recording {
  std::vector<std::string> body_names;
  std::vector<std::string> tissue_names;
  double time_step_s = 0.0;
  std::vector<State> frames;
};

}  // namespace arthro::sim
