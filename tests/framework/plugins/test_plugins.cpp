// Test plugins: a scripted cell, camera, arm and gripper plus minimal algorithm steps, so
// the pick loop and the loader are exercised through real shared libraries.
#include "test_world.hpp"

#include <boost/dll/alias.hpp>

#include <cmath>
#include <set>
#include <stdexcept>

using namespace pilegrasp;

namespace {

class ScriptedCell final : public Cell {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("objects").integer(3).range(0, 10).unit("1").doc("objects in the pile"),
            ParamBuilder("invisible").boolean(false).doc("camera sees nothing (objects remain)"),
            ParamBuilder("beside_workspace").integer(0).range(0, 10).unit("1")
                .doc("the last N objects lie beside the workspace (seen and picked, reported outside it)")};
  }
  Eigen::Isometry3d table_to_base() const override { return Eigen::Isometry3d::Identity(); }
  std::optional<GroundTruth> ground_truth() const override {
    GroundTruth t;
    for (int k : present_) (k >= n_ - beside_ ? t.objects_out_of_workspace : t.objects_in_workspace).push_back(k);
    t.lifted_last_attempt.assign(lifted_.begin(), lifted_.end());
    t.object_at = [this](double x, double) -> std::optional<int> {
      int k = test_world::object_at_x(x);
      if (present_.count(k)) return k;
      return std::nullopt;
    };
    return t;
  }
  std::optional<Eigen::Vector3d> bin_position() const override { return Eigen::Vector3d(0, 0.5, 0.3); }

  std::set<int> present_;
  std::set<int> lifted_;
  bool invisible_ = false;
  Eigen::Vector3d tool_{0, 0, 0.5};

 protected:
  void do_configure(const Parameters& p) override {
    n_ = static_cast<int>(p.get_int("objects"));
    invisible_ = p.get_bool("invisible");
    beside_ = static_cast<int>(p.get_int("beside_workspace"));
    do_reset(0);
  }
  Status do_reset(std::uint64_t) override {
    present_.clear();
    lifted_.clear();
    for (int k = 0; k < n_; ++k) present_.insert(k);
    return Status::success();
  }
  int n_ = 0;
  int beside_ = 0;
};

ScriptedCell& cell_of(const PluginBase& p) {
  auto* c = dynamic_cast<ScriptedCell*>(p.context().cell);
  if (!c) throw std::runtime_error("test devices need the test_cell");
  return *c;
}

class ScriptedCamera final : public Camera {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("fail_after").integer(0).range(0, 1000).unit("1").doc("frames before a fault (0 = never)"),
            ParamBuilder("end_after").integer(0).range(0, 1000).unit("1").doc("frames before the recording ends (0 = never)")};
  }
 protected:
  void do_configure(const Parameters& p) override {
    fail_after_ = static_cast<int>(p.get_int("fail_after"));
    end_after_ = static_cast<int>(p.get_int("end_after"));
    cell_of(*this);
  }
  Result<RgbdFrame> do_grab(std::chrono::milliseconds) override {
    if (end_after_ > 0 && grabbed_++ >= end_after_) return Status::error(ErrorCode::EndOfStream, "recording ended");
    if (fail_after_ > 0 && ++frames_ > fail_after_) return Status::error(ErrorCode::Disconnected, "test camera lost");
    ScriptedCell& c = cell_of(*this);
    RgbdFrame f;
    f.intrinsics = {test_world::kFrameWidth, test_world::kFrameHeight, 10, 10, 8, 2};
    f.depth.assign(test_world::kFrameWidth * test_world::kFrameHeight, 1.0f);
    f.color.assign(f.depth.size() * 3, 0);
    if (!c.invisible_)
      for (int k : c.present_) f.depth[k] = 0.5f;
    f.has_camera_to_table = true;
    f.sequence = static_cast<std::uint64_t>(frames_);
    return f;
  }
  int fail_after_ = 0;
  int end_after_ = 0;
  int grabbed_ = 0;
  int frames_ = 0;
};

class ScriptedArm final : public Arm {
 public:
  static ParamSchema schema() { return {ParamBuilder("fault_on_move").integer(0).range(0, 1000).unit("1").doc("move number that faults (0 = never)")}; }
  int moves_ = 0;
 protected:
  void do_configure(const Parameters& p) override { fault_on_ = static_cast<int>(p.get_int("fault_on_move")); }
  Status do_move_to(const Pose& target, double, double) override {
    if (fault_on_ > 0 && ++moves_ == fault_on_) return Status::error(ErrorCode::DeviceFault, "protective stop (test)");
    cell_of(*this).tool_ = target.position;
    return Status::success();
  }
  Status do_stop() override { return Status::success(); }
  Result<ArmState> do_state() override { return ArmState{}; }
  int fault_on_ = 0;
};

class ScriptedGripper final : public Gripper {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("grasps_hold").boolean(true).doc("closing on an object lifts it"),
            ParamBuilder("fail_first").integer(0).range(0, 1000).unit("1").doc("the first N closes lift nothing"),
            ParamBuilder("drop_first").integer(0).range(0, 1000).unit("1")
                .doc("the first N lifted objects slip out on the way to the bin (fall back on the table)")};
  }
 protected:
  void do_configure(const Parameters& p) override {
    hold_ = p.get_bool("grasps_hold");
    fail_first_ = static_cast<int>(p.get_int("fail_first"));
    drop_first_ = static_cast<int>(p.get_int("drop_first"));
  }
  Status do_activate() override { return Status::success(); }
  Status do_move(double width, double, double) override {
    ScriptedCell& c = cell_of(*this);
    if (width <= 1e-6) {  // close
      c.lifted_.clear();
      const int k = test_world::object_at_x(c.tool_.x());
      const bool slips = closes_++ < fail_first_;
      if (hold_ && !slips && c.present_.count(k)) c.lifted_.insert(k);
    } else if (!c.lifted_.empty() && c.tool_.y() > 0.4) {  // open above the bin
      for (int k : c.lifted_) c.present_.erase(k);
    }
    return Status::success();
  }
  Result<GripperStatus> do_status() override {
    ScriptedCell& c = cell_of(*this);
    if (!c.lifted_.empty() && c.tool_.y() > 0.4 && drops_++ < drop_first_) c.lifted_.clear();  // lost on the way
    return GripperStatus{true, false, !c.lifted_.empty(), 0, 0, ""};
  }
  bool hold_ = true;
  int fail_first_ = 0, closes_ = 0, drop_first_ = 0, drops_ = 0;
};

class DecodingSegmenter final : public Segmenter {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("half_size").number(0.02).range(0.001, 0.2).unit("m").doc("half side of each square footprint")};
  }
 protected:
  void do_configure(const Parameters& p) override { half_ = p.get_double("half_size"); }
  std::vector<DetectedObject> do_segment(const RgbdFrame& f) override {
    std::vector<DetectedObject> out;
    for (int k = 0; k < test_world::kFrameWidth; ++k) {
      if (!(f.depth[k] < 0.75f)) continue;
      DetectedObject o;
      o.id = k + 1;
      const double x = test_world::object_x(k);
      o.polygon_m = {{x - half_, -half_}, {x + half_, -half_}, {x + half_, half_}, {x - half_, half_}};
      o.centroid_m = {x, 0, 0.02};
      o.area_m2 = 4 * half_ * half_;
      o.top_height_m = 0.04;
      o.volume_m3 = 0.0016 * 0.04;
      out.push_back(o);
    }
    return out;
  }
  double half_ = 0.02;
};

class PinchSampler final : public GraspSampler {
 public:
  static ParamSchema schema() { return {ParamBuilder("per_object").integer(2).range(1, 100).unit("1").doc("hypotheses per object")}; }
 protected:
  void do_configure(const Parameters& p) override { n_ = static_cast<int>(p.get_int("per_object")); }
  std::vector<GraspHypothesis> do_sample(const Scene&, const DetectedObject& o) override {
    std::vector<GraspHypothesis> hs;
    for (int i = 0; i < n_; ++i) {
      GraspHypothesis h;
      h.object_id = o.id;
      h.index_in_object = i;
      const double off = 0.002 * i;
      double half = 0.02;  // across the footprint in x
      if (!o.polygon_m.empty()) half = std::abs(o.polygon_m[1].x() - o.polygon_m[0].x()) / 2;
      h.contacts[0] = {{o.centroid_m.x() - half, off, 0.02}, {-1, 0, 0}};
      h.contacts[1] = {{o.centroid_m.x() + half, off, 0.02}, {1, 0, 0}};
      h.width_m = 2 * half;
      h.centre = {o.centroid_m.x(), off, 0.02};
      h.approach_height_m = 0.02;
      h.object_centroid = o.centroid_m;
      h.object_mass_kg = 0.1;
      hs.push_back(h);
    }
    return hs;
  }
  int n_ = 2;
};

class WidthFilter final : public GraspFilter {
 public:
  static ParamSchema schema() { return {ParamBuilder("max_width").number(0.085).range(0, 1).unit("m").doc("drop wider grasps")}; }
 protected:
  void do_configure(const Parameters& p) override { max_ = p.get_double("max_width"); }
  void do_apply(const Scene&, std::vector<GraspHypothesis>& hs) override {
    for (auto& h : hs)
      if (!h.rejected() && h.width_m > max_) h.rejected_reason = "test_width: wider than max_width";
  }
  double max_ = 0.085;
};

class ConstantIndex final : public RobustnessIndex {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("value").number(10).range(-1e6, 1e6).unit("N").doc("value of every grasp"),
            ParamBuilder("bound_slack").number(1.0).range(0, 1e6).unit("N").doc("upper bound minus value"),
            ParamBuilder("early_exit").boolean(false).doc("evaluate_above stops on grasps below the floor")};
  }
  std::string unit() const override { return "N"; }
  Better better() const override { return Better::Higher; }
 protected:
  void do_configure(const Parameters& p) override {
    value_ = p.get_double("value");
    slack_ = p.get_double("bound_slack");
    early_exit_ = p.get_bool("early_exit");
  }
  IndexResult do_evaluate(const GraspWrenchInput& g) override {
    // Prefers grasps whose contacts are nearer the centroid's y, so the choice is testable.
    const double v = value_ - std::abs(g.contacts[0].position.y() - g.centroid.y());
    return IndexResult{v, true, v, "N", Better::Higher, v >= 0 ? "inside" : "outside"};
  }
  IndexResult do_evaluate_above(const GraspWrenchInput& g, double floor) override {
    IndexResult r = do_evaluate(g);
    if (early_exit_ && r.score < floor) r = IndexResult{kNaN, false, r.score, "N", Better::Higher, "", true};
    return r;
  }
  double do_score_upper_bound(const GraspWrenchInput& g) override {
    return value_ - std::abs(g.contacts[0].position.y() - g.centroid.y()) + slack_;
  }
  double value_ = 10, slack_ = 1;
  bool early_exit_ = false;
};

class ThrowingIndex final : public RobustnessIndex {
 public:
  static ParamSchema schema() { return {}; }
  std::string unit() const override { return "1"; }
  Better better() const override { return Better::Higher; }
 protected:
  void do_configure(const Parameters&) override { throw std::runtime_error("cannot open calibration table"); }
  IndexResult do_evaluate(const GraspWrenchInput&) override { return {}; }
};

class RequiredParamSampler final : public GraspSampler {
 public:
  static ParamSchema schema() {
    return {ParamBuilder("spacing").required(ParamType::Double).range(0.001, 0.1).unit("m").doc("required spacing"),
            ParamBuilder("mode").word("fast", {"fast", "exact"}).doc("a word with choices"),
            ParamBuilder("box").numbers({0, 0, 0, 0, 0, 0}, 6).or_type(ParamType::String).choices({"weight"}).unit("N").doc("six numbers or 'weight'"),
            ParamBuilder("count").integer(3).range(1, 10).unit("1").doc("an integer")};
  }
 protected:
  void do_configure(const Parameters&) override {}
  std::vector<GraspHypothesis> do_sample(const Scene&, const DetectedObject&) override { return {}; }
};

}  // namespace

PILEGRASP_PLUGIN_LIBRARY(
    make_plugin_entry<ScriptedCell>("test_cell", "1.0.0", "scripted cell"),
    make_plugin_entry<ScriptedCamera>("test_camera", "1.0.0", "scripted camera"),
    make_plugin_entry<ScriptedArm>("test_arm", "1.0.0", "scripted arm"),
    make_plugin_entry<ScriptedGripper>("test_gripper", "1.0.0", "scripted gripper"),
    make_plugin_entry<DecodingSegmenter>("test_segmenter", "1.0.0", "decodes the scripted frame"),
    make_plugin_entry<PinchSampler>("test_sampler", "1.0.0", "two pinches per object"),
    make_plugin_entry<WidthFilter>("test_width_filter", "1.0.0", "width filter"),
    make_plugin_entry<ConstantIndex>("test_index", "1.0.0", "constant index"),
    make_plugin_entry<ThrowingIndex>("test_throwing_index", "1.0.0", "throws in configure"),
    make_plugin_entry<RequiredParamSampler>("test_schema_sampler", "1.0.0", "schema corner cases"))
