// The planner's sample stage (framework/src/planner.cpp) with change detection: unchanged
// objects get the hypotheses sampled for them before, unfiltered, in scene order between the
// fresh samples of changed objects, and stay reusable over several plans. Stand-in plugins
// around the parallel_lines sampler, so the expected hypotheses are the library's own.
#include <catch2/catch.hpp>
#include <pilegrasp/grasping/grasping.hpp>
#include <pilegrasp/planner.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include <sched.h>
#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <vector>

using namespace pilegrasp;
namespace g = pilegrasp::grasping;

namespace {

class FixedSegmenter final : public Segmenter {
 public:
  std::vector<DetectedObject> objects;
 protected:
  void do_configure(const Parameters&) override {}
  std::vector<DetectedObject> do_segment(const RgbdFrame&) override { return objects; }
};

/// Marks exactly the objects whose ids are in `changed` (and all of them without a previous frame).
class ListedChanges final : public ChangeDetector {
 public:
  std::set<int> changed;
 protected:
  void do_configure(const Parameters&) override {}
  ChangeReport do_detect(const RgbdFrame* previous, const std::vector<DetectedObject>&, const RgbdFrame&,
                         std::vector<DetectedObject>& current) override {
    ChangeReport report;
    for (auto& o : current) {
      o.changed = !previous || changed.count(o.id) > 0;
      (o.changed ? report.changed_ids : report.kept_ids).push_back(o.id);
    }
    return report;
  }
};

class CountingSampler final : public GraspSampler {
 public:
  std::atomic<int> calls = 0;  // the planner samples objects in parallel
 protected:
  void do_configure(const Parameters&) override {}
  std::vector<GraspHypothesis> do_sample(const Scene&, const DetectedObject& object) override {
    ++calls;
    return g::sample_parallel_lines(object, {});
  }
};

/// Rejects everything while `active`, so that a reused hypothesis that kept the reason from
/// the plan that sampled it would show.
class RejectAll final : public GraspFilter {
 public:
  bool active = true;
 protected:
  void do_configure(const Parameters&) override {}
  void do_apply(const Scene&, std::vector<GraspHypothesis>& hypotheses) override {
    // (From a std::string: assigning the literal trips GCC 12's false -Wrestrict, bug 105329.)
    const std::string reason = "reject_all: test";
    if (active)
      for (auto& h : hypotheses) h.rejected_reason = reason;
  }
};

class UnitIndex final : public RobustnessIndex {
 public:
  [[nodiscard]] std::string unit() const override { return "1"; }
  [[nodiscard]] Better better() const override { return Better::Higher; }
 protected:
  void do_configure(const Parameters&) override {}
  IndexResult do_evaluate(const GraspWrenchInput&) override {
    IndexResult r;
    r.value = r.score = 1.0;
    r.feasible = true;
    r.unit = std::string("1");
    return r;
  }
};

/// The parallel_lines sampler, plus a record of calls that overlapped in time (each call waits,
/// up to `patience`, for another to be in flight) and a failure for the listed object ids.
class OverlapSampler final : public GraspSampler {
 public:
  std::atomic<int> in_flight = 0, overlapped = 0;
  std::set<int> failing;
  std::chrono::milliseconds patience{500};
 protected:
  void do_configure(const Parameters&) override {}
  std::vector<GraspHypothesis> do_sample(const Scene&, const DetectedObject& object) override {
    ++in_flight;
    const auto until = std::chrono::steady_clock::now() + patience;
    while (in_flight.load() < 2 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (in_flight.load() >= 2) ++overlapped;
    auto out = g::sample_parallel_lines(object, {});
    --in_flight;
    if (failing.count(object.id)) throw std::runtime_error("test sampler fails on object " + std::to_string(object.id));
    return out;
  }
};

template <class Interface, class T>
PluginHandle<Interface> handle(std::unique_ptr<T> p, T*& raw) {
  raw = p.get();
  return PluginHandle<Interface>(nullptr, std::unique_ptr<Interface>(std::move(p)), "test");
}

/// A frame for the stand-in segmenter (which ignores it).
RgbdFrame small_frame() {
  RgbdFrame frame;
  frame.intrinsics = {16, 4, 10, 10, 8, 2};
  frame.depth.assign(64, 1.0f);
  return frame;
}

Polygon2d box(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

Polygon2d circle(double cx, double cy, double r, int n, bool ccw = true) {
  Polygon2d p;
  for (int i = 0; i < n; ++i) {
    const double a = (ccw ? 1 : -1) * 2 * M_PI * i / n;
    p.emplace_back(cx + r * std::cos(a), cy + r * std::sin(a));
  }
  return p;
}

DetectedObject object(int id, Polygon2d outer, std::vector<Polygon2d> holes = {}) {
  DetectedObject o;
  o.id = id;
  o.polygon_m = std::move(outer);
  o.holes_m = std::move(holes);
  o.top_height_m = 0.04;
  o.volume_m3 = 1e-4;
  return o;
}

std::vector<GraspHypothesis> sampled(const std::vector<DetectedObject>& objects) {
  std::vector<GraspHypothesis> all;
  for (const auto& o : objects) {
    const auto h = g::sample_parallel_lines(o, {});
    all.insert(all.end(), h.begin(), h.end());
  }
  return all;
}

/// Same hypotheses, same order, bit for bit in what the sampler sets; none filtered yet.
void check_same_unfiltered(const std::vector<GraspHypothesis>& got, const std::vector<GraspHypothesis>& want) {
  REQUIRE(got.size() == want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    INFO("hypothesis " << i);
    CHECK(got[i].object_id == want[i].object_id);
    CHECK(got[i].index_in_object == want[i].index_in_object);
    CHECK(got[i].contacts[0].position == want[i].contacts[0].position);
    CHECK(got[i].contacts[1].position == want[i].contacts[1].position);
    CHECK(got[i].contacts[0].normal == want[i].contacts[0].normal);
    CHECK(got[i].contacts[1].normal == want[i].contacts[1].normal);
    CHECK(got[i].width_m == want[i].width_m);
    CHECK(got[i].yaw_rad == want[i].yaw_rad);
    CHECK(got[i].object_mass_kg == want[i].object_mass_kg);
  }
}

}  // namespace

TEST_CASE("the planner reuses unchanged objects' hypotheses, unfiltered, in scene order, over several plans") {
  FixedSegmenter* segmenter = nullptr;
  ListedChanges* changes = nullptr;
  CountingSampler* sampler = nullptr;
  RejectAll* reject = nullptr;
  UnitIndex* index = nullptr;
  Pipeline pipeline;
  pipeline.segmenter = handle<Segmenter>(std::make_unique<FixedSegmenter>(), segmenter);
  pipeline.change_detector = handle<ChangeDetector>(std::make_unique<ListedChanges>(), changes);
  pipeline.sampler = handle<GraspSampler>(std::make_unique<CountingSampler>(), sampler);
  pipeline.filters.push_back(handle<GraspFilter>(std::make_unique<RejectAll>(), reject));
  pipeline.index = handle<RobustnessIndex>(std::make_unique<UnitIndex>(), index);

  const RgbdFrame frame = small_frame();

  std::vector<DetectedObject> scene = {
      object(1, box(0, 0, 0.04, 0.03)),
      object(2, circle(0.2, 0, 0.03, 24), {circle(0.2, 0, 0.015, 12, false)}),
      object(3, {{0.4, 0}, {0.46, 0}, {0.42, 0.05}}),
  };
  segmenter->objects = scene;
  Planner planner(pipeline, GripperDescription{}, PlannerOptions{});

  const PlanResult first = planner.plan(frame);
  const auto first_expected = sampled(scene);
  CHECK(sampler->calls == 3);
  CHECK(first.hypotheses_reused == 0);
  CHECK(first.hypotheses_regenerated == static_cast<int>(first_expected.size()));
  REQUIRE(std::all_of(first.hypotheses.begin(), first.hypotheses.end(), [](const GraspHypothesis& h) { return h.rejected(); }));

  // Object 2 moves; 1 and 3 stay: their hypotheses come back without the filter's reasons.
  for (auto& p : scene[1].polygon_m) p += Eigen::Vector2d(0.003, 0.001);
  for (auto& h : scene[1].holes_m)
    for (auto& p : h) p += Eigen::Vector2d(0.003, 0.001);
  segmenter->objects = scene;
  changes->changed = {2};
  reject->active = false;
  const PlanResult second = planner.plan(frame);
  const auto second_expected = sampled(scene);
  CHECK(sampler->calls == 4);
  const auto on = [](const std::vector<GraspHypothesis>& hs, int id) {
    return static_cast<int>(std::count_if(hs.begin(), hs.end(), [&](const GraspHypothesis& h) { return h.object_id == id; }));
  };
  CHECK(second.hypotheses_regenerated == on(second_expected, 2));
  CHECK(second.hypotheses_reused == on(second_expected, 1) + on(second_expected, 3));
  REQUIRE(on(second_expected, 2) > 0);
  check_same_unfiltered(second.hypotheses, second_expected);
  for (const auto& h : second.hypotheses) {
    CHECK(h.rejected_reason.empty());
    CHECK(std::isnan(h.interference_score));
  }
  // The moved object's samples differ from before (else the check above proves nothing for it).
  const auto first_of_2 = std::find_if(first.hypotheses.begin(), first.hypotheses.end(), [](const GraspHypothesis& h) { return h.object_id == 2; });
  const auto second_of_2 = std::find_if(second.hypotheses.begin(), second.hypotheses.end(), [](const GraspHypothesis& h) { return h.object_id == 2; });
  REQUIRE(first_of_2 != first.hypotheses.end());
  REQUIRE(second_of_2 != second.hypotheses.end());
  CHECK(first_of_2->contacts[0].position != second_of_2->contacts[0].position);

  // Nothing changes: every object reuses, including those reused in the plan before.
  changes->changed = {};
  const PlanResult third = planner.plan(frame);
  CHECK(sampler->calls == 4);
  CHECK(third.hypotheses_regenerated == 0);
  CHECK(third.hypotheses_reused == static_cast<int>(second_expected.size()));
  check_same_unfiltered(third.hypotheses, second_expected);

  // A new object and a changed one are sampled; the others still reuse.
  scene.push_back(object(4, box(0.6, 0, 0.63, 0.05)));
  segmenter->objects = scene;
  changes->changed = {1, 4};
  const PlanResult fourth = planner.plan(frame);
  CHECK(sampler->calls == 6);
  const auto fourth_expected = sampled(scene);
  CHECK(fourth.hypotheses_regenerated == on(fourth_expected, 1) + on(fourth_expected, 4));
  CHECK(fourth.hypotheses_reused == on(fourth_expected, 2) + on(fourth_expected, 3));
  check_same_unfiltered(fourth.hypotheses, fourth_expected);
}

TEST_CASE("the planner samples objects on several threads, keeps scene order and reports the first failing object") {
  FixedSegmenter* segmenter = nullptr;
  OverlapSampler* sampler = nullptr;
  UnitIndex* index = nullptr;
  Pipeline pipeline;
  pipeline.segmenter = handle<Segmenter>(std::make_unique<FixedSegmenter>(), segmenter);
  pipeline.sampler = handle<GraspSampler>(std::make_unique<OverlapSampler>(), sampler);
  pipeline.index = handle<RobustnessIndex>(std::make_unique<UnitIndex>(), index);
  const RgbdFrame frame = small_frame();
  std::vector<DetectedObject> scene;
  for (int id = 1; id <= 8; ++id)
    scene.push_back(id % 2 ? object(id, box(0.1 * id, 0, 0.1 * id + 0.03 + 0.002 * id, 0.04))
                           : object(id, circle(0.1 * id, 0.2, 0.02 + 0.001 * id, 20)));
  segmenter->objects = scene;
  Planner planner(pipeline, GripperDescription{}, PlannerOptions{});

  const PlanResult plan = planner.plan(frame);
  check_same_unfiltered(plan.hypotheses, sampled(scene));
  // With several cores to run on (the affinity mask, which the thread pool follows) some calls
  // ran at the same time; a serial planner leaves every call waiting alone.
  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  if (sched_getaffinity(0, sizeof cpus, &cpus) == 0 && CPU_COUNT(&cpus) > 1) CHECK(sampler->overlapped.load() > 0);

  // Objects 3 and 6 fail: the error is object 3's, as a loop in scene order would report.
  sampler->failing = {6, 3};
  sampler->patience = std::chrono::milliseconds(0);
  Planner failing(pipeline, GripperDescription{}, PlannerOptions{});
  for (int attempt = 0; attempt < 5; ++attempt) {
    try {
      (void)failing.plan(frame);
      FAIL("the plan should throw");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()) == "test sampler fails on object 3");
    }
  }
}
