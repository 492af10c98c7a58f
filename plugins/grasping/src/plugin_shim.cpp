// Plugin entries wrapping the pilegrasp_grasping algorithm library.
#include <boost/dll/alias.hpp>
#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/grasping/grasping.hpp>

namespace {

using pilegrasp::GraspHypothesis;
using pilegrasp::ParamBuilder;
using pilegrasp::ParamSchema;
using pilegrasp::Parameters;
using pilegrasp::Scene;
namespace grasping = pilegrasp::grasping;

class ParallelLinesSampler final : public pilegrasp::GraspSampler {
 public:
  static ParamSchema schema() {
    return {
        ParamBuilder("line_spacing").number(0.005).range(1e-4, 1.0).unit("m")
            .doc("spacing of the parallel lines laid over the top-view contour"),
        ParamBuilder("angle_step_deg").number(10.0).range(0.1, 180.0).unit("deg")
            .doc("angle between consecutive line directions; directions cover [0, 180) deg"),
        ParamBuilder("grasp_depth").number(0.02).range(0.0, 1.0).unit("m")
            .doc("pads close this far below the object's top"),
        ParamBuilder("min_finger_clearance").number(0.005).range(0.0, 1.0).unit("m")
            .doc("pad bottom never lower than this above the table"),
        ParamBuilder("object_density").number(500.0).range(1.0, 25000.0).unit("kg/m^3")
            .doc("object mass = density x estimated volume (the paper lists density among its parameters)"),
    };
  }

 protected:
  void do_configure(const Parameters& p) override {
    options_.line_spacing = p.get_double("line_spacing");
    options_.angle_step_deg = p.get_double("angle_step_deg");
    options_.grasp_depth = p.get_double("grasp_depth");
    options_.min_finger_clearance = p.get_double("min_finger_clearance");
    options_.object_density = p.get_double("object_density");
  }
  std::vector<GraspHypothesis> do_sample(const Scene&, const pilegrasp::DetectedObject& object) override {
    return grasping::sample_parallel_lines(object, options_);
  }

 private:
  grasping::ParallelLinesOptions options_;
};

class StrokeFilter final : public pilegrasp::GraspFilter {
 public:
  static ParamSchema schema() { return {}; }

 protected:
  void do_configure(const Parameters&) override {}
  void do_apply(const Scene& scene, std::vector<GraspHypothesis>& h) override {
    grasping::apply_stroke_filter(scene.gripper, h);
  }
};

class FingerCollisionFilter final : public pilegrasp::GraspFilter {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("include_own_object").boolean(false)
                .doc("also reject pads landing on the grasped object's own material (non-convex shapes)"),
            ParamBuilder("own_object_tolerance").number(0.001).range(0.0, 0.05).unit("m")
                .doc("the own-object test rejects a pad only where the object reaches more than this into it "
                     "or buries a pad corner deeper than this (shallower contour detail is segmentation "
                     "staircase / noise, not a bulge)")};
  }

 protected:
  void do_configure(const Parameters& p) override {
    options_.include_own_object = p.get_bool("include_own_object");
    options_.own_object_tolerance = p.get_double("own_object_tolerance");
  }
  void do_apply(const Scene& scene, std::vector<GraspHypothesis>& h) override {
    grasping::apply_finger_collision_filter(scene, h, options_);
  }

 private:
  grasping::FingerCollisionOptions options_;
};

class FieldOfViewFilter final : public pilegrasp::GraspFilter {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("border_px").number(2.0).range(0.0, 100.0).unit("px")
                .doc("finger pads must project at least this far inside the image border")};
  }

 protected:
  void do_configure(const Parameters& p) override { options_.border_px = p.get_double("border_px"); }
  void do_apply(const Scene& scene, std::vector<GraspHypothesis>& h) override {
    grasping::apply_field_of_view_filter(scene, h, options_);
  }

 private:
  grasping::FieldOfViewOptions options_;
};

class ReachabilityFilter final : public pilegrasp::GraspFilter {
 public:
  static ParamSchema schema() { return {}; }

 protected:
  void do_configure(const Parameters&) override {}
  void do_apply(const Scene& scene, std::vector<GraspHypothesis>& h) override {
    grasping::apply_reachability_filter(scene, h);
  }
};

class FrictionConeFilter final : public pilegrasp::GraspFilter {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("angle_margin_deg").number(0.0).range(0.0, 45.0).unit("deg")
                .doc("the cone half-angle is atan(gripper friction_coefficient) minus this margin")};
  }

 protected:
  void do_configure(const Parameters& p) override { options_.angle_margin_deg = p.get_double("angle_margin_deg"); }
  void do_apply(const Scene& scene, std::vector<GraspHypothesis>& h) override {
    grasping::apply_friction_cone_filter(scene, h, options_);
  }

 private:
  grasping::FrictionConeOptions options_;
};

class InterferenceRanker final : public pilegrasp::ObjectRanker {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("max_clearance_score").number(0.1).range(1e-4, 10.0).unit("m")
                .doc("pad clearances are capped at this value (an object with no neighbour needs a finite score)")};
  }

 protected:
  void do_configure(const Parameters& p) override { options_.max_clearance_score = p.get_double("max_clearance_score"); }
  pilegrasp::ObjectRanking do_rank(const Scene& scene, std::vector<GraspHypothesis>& h) override {
    return grasping::rank_by_interference(scene, h, options_);
  }

 private:
  grasping::InterferenceOptions options_;
};

}  // namespace

PILEGRASP_PLUGIN_LIBRARY(
    pilegrasp::make_plugin_entry<ParallelLinesSampler>(
        "parallel_lines", "1.0.0", "parallel-line pattern over the top-view contour (paper 4.2)"),
    pilegrasp::make_plugin_entry<StrokeFilter>(
        "stroke", "1.0.0", "drops pairs wider than max_stroke or narrower than min_stroke (paper 4.3)"),
    pilegrasp::make_plugin_entry<FingerCollisionFilter>(
        "finger_collision", "1.0.0", "drops grasps whose finger pads land on a neighbouring object (paper 4.3)"),
    pilegrasp::make_plugin_entry<FieldOfViewFilter>(
        "field_of_view", "1.0.0", "drops grasps whose finger pads descend outside the camera's view (unobserved space)"),
    pilegrasp::make_plugin_entry<ReachabilityFilter>(
        "reachability", "1.0.0", "drops grasps whose tool pose the cell's inverse kinematics cannot reach"),
    pilegrasp::make_plugin_entry<FrictionConeFilter>(
        "friction_cone", "1.0.0", "drops grasps whose flat-pad push leaves a contact's Coulomb cone"),
    pilegrasp::make_plugin_entry<InterferenceRanker>(
        "interference", "1.0.0", "interference matrix and global interference score ranking (paper 4.3, Fig. 4)"))
