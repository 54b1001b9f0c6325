// The implant objective on the sample elbow (its spec read from samples/elbow/joint.yaml): the
// seating of an implant the forearm cannot clear.
#include "optimize/implant_objective.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/implant/family.h"
#include "pipeline/internal/study.h"
#include "pipeline/joint_config.h"
#include "support/temp_dir.h"

namespace arthro::optimize {
namespace {

TEST(ImplantObjective, the_equilibrium_model_starts_from_the_best_seat_where_the_clearance_cannot_be_reached) {
  // An implant 95 % of the way from the defaults to the corner of the axis box (found by SLSQP in
  // the recovery): the ulna's notch embraces it, and no push of the forearm reaches the 0.2 mm
  // clearance. The dynamic model cannot start there; the equilibrium model, whose cartilage may
  // start compressed, starts from the best seat, with the bone surfaces apart. (At the corner
  // itself, since the sample's notch conforms to the trochlea, neither model can start: the
  // bones would cross.)
  sim::JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  ObjectiveSettings settings;
  settings.free = {"capitellum_sagittal_radius_mm", "trochlear_sulcus_radius_mm", "axis_offset_y_mm", "axis_offset_z_mm", "axis_varus_valgus_deg", "axis_internal_external_deg"};
  const std::vector<double> x = {11.249635144290394, 8.606224578500935, 2.0, -2.0, -1.0285712742152935, 0.4419789931464635};
  JointMeasure native;
  native.slack_length_m.assign(spec.anatomy.tissues.size(), 0.05);
  const auto& family = mesh::implant::family(settings.family);
  for (const sim::JointModel model : {sim::JointModel::dynamic, sim::JointModel::equilibrium}) {
    spec.model = model;
    const ImplantObjective objective(spec, pipeline::internal::placement_for(spec, family), settings, Targets{native}, mesh::implant::default_values(family));
    const std::vector<double> defaults = objective.values(objective.start());
    std::vector<double> v = objective.values(x);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = defaults[i] + 0.95 * (v[i] - defaults[i]);
    if (model == sim::JointModel::dynamic) {
      EXPECT_THROW(objective.implanted_spec(v), ProcessError);
      continue;
    }
    double seat = 0;
    const sim::JointSpec seated = objective.implanted_spec(v, nullptr, &seat);
    EXPECT_GT(seat, 0.0);
    EXPECT_LE(seat, settings.max_seat_m);
    Progress progress;
    EXPECT_NO_THROW(sim::build_joint(seated, progress));  // the bone surfaces do not cross
  }
}

// An implant the six-parameter least-squares recovery asked for (a Jacobian point): its union
// with the bone leaves slivers along the intersection curve, and one of them, at the distal
// articular surface, turned the pseudo-normal of its vertex round, so a radius shell sphere 27 mm
// below the humerus read as 26.5 mm inside it and the evaluation failed ("interpenetrate at the
// initial pose"). The sign at such features is taken from rays (mesh::SignedDistance).
TEST(ImplantObjective, a_sliver_of_the_installed_implant_does_not_turn_the_forearm_inside_out) {
  sim::JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  spec.model = sim::JointModel::equilibrium;
  ObjectiveSettings settings;
  settings.free = {"capitellum_sagittal_radius_mm", "trochlear_sulcus_radius_mm", "axis_offset_y_mm", "axis_offset_z_mm", "axis_varus_valgus_deg", "axis_internal_external_deg"};
  const std::vector<double> x = {12.335997890815914, 9.507118790913307, 1.011135612005659, -0.8221610657023692, 2.574826871426893, -1.218481877322505};
  JointMeasure native;
  native.slack_length_m.assign(spec.anatomy.tissues.size(), 0.05);
  const auto& family = mesh::implant::family(settings.family);
  const ImplantObjective objective(spec, pipeline::internal::placement_for(spec, family), settings, Targets{native}, mesh::implant::default_values(family));
  const sim::JointSpec seated = objective.implanted_spec(objective.values(x));
  Progress progress;
  EXPECT_NO_THROW(sim::build_joint(seated, progress));
}

// The sample's isometric ligaments originate on its cartilage's flexion axis (on_axis): an
// implanted joint keeps them where the native joint put them, on the bone, though its own
// articular axis is the implant's (and its forearm's cartilage is handed in, not shaped, so a
// build would otherwise take the frame's axis, 4.7 deg and 1.4 mm away).
TEST(ImplantObjective, an_implanted_joint_keeps_the_natives_attachments_on_the_axis) {
  sim::JointSpec spec = pipeline::load_joint_spec(test::source_path("samples/elbow/joint.yaml"));
  spec.model = sim::JointModel::equilibrium;
  Progress progress;
  const sim::Joint native_joint = sim::build_joint(spec, progress);
  ASSERT_EQ(native_joint.axis_attachments.size(), 3u);
  ObjectiveSettings settings;
  JointMeasure native;
  native.slack_length_m.assign(spec.anatomy.tissues.size(), 0.05);
  const auto& family = mesh::implant::family(settings.family);
  const ImplantObjective objective(spec, pipeline::internal::placement_for(spec, family), settings, Targets{native}, mesh::implant::default_values(family));
  const sim::Joint implanted = sim::build_joint(objective.implanted_spec(objective.values(objective.start())), progress);
  EXPECT_TRUE(implanted.axis_attachments.empty());
  ASSERT_EQ(implanted.model.tissues.size(), native_joint.model.tissues.size());
  for (std::size_t t = 0; t < spec.anatomy.tissues.size(); ++t) {
    SCOPED_TRACE(spec.anatomy.tissues[t].name);
    EXPECT_LT((implanted.model.tissues[t].origin.p_B - native_joint.model.tissues[t].origin.p_B).norm(), 1e-12);
    EXPECT_LT((implanted.model.tissues[t].insertion.p_B - native_joint.model.tissues[t].insertion.p_B).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace arthro::optimize
