// bench_quality: per-grasp time of each index and method on random pinch grasps (issue 3).
// After the Google Benchmark runs, prints per-grasp medians of fast and qhull_reference on the
// same grasps and their ratio, measured in this binary.
#include <benchmark/benchmark.h>

#include "random_grasps.hpp"
#include "synthetic_pile.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace pilegrasp::quality;

namespace {

const std::vector<golden::Case>& pool() {
  static const std::vector<golden::Case> cases = [] {
    std::mt19937_64 rng(424242);
    std::vector<golden::Case> out;
    for (int i = 0; i < 32; ++i) {
      golden::Case c = random_grasps::make_case(rng, random_grasps::Kind::Inside);
      c.box.center_is_weight = true;  // the paper's box, at the weight
      out.push_back(c);
    }
    return out;
  }();
  return cases;
}

template <class F>
void run(benchmark::State& state, F&& f) {
  const auto& cases = pool();
  std::size_t i = 0;
  for (auto _ : state) {
    const golden::Case& c = cases[i++ % cases.size()];
    const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
    benchmark::DoNotOptimize(f(g));
  }
}

Method method_of(const benchmark::State& state) { return state.range(0) ? Method::QhullReference : Method::Fast; }

void BM_equilibrium_robustness(benchmark::State& state) {
  const Method m = method_of(state);
  run(state, [m](const GraspGeometry& g) { return equilibrium_robustness(g, m).s; });
}
void BM_scaling_factor(benchmark::State& state) {
  const Method m = method_of(state);
  run(state, [m](const GraspGeometry& g) { return scaling_factor(g, m); });
}
void BM_ferrari_canny(benchmark::State& state) {
  const Method m = method_of(state);
  run(state, [m](const GraspGeometry& g) { return ferrari_canny_l1(g, m); });
}
void BM_net_force(benchmark::State& state) {
  run(state, [](const GraspGeometry& g) { return net_force(g).value; });
}
void BM_robustness_upper_bound(benchmark::State& state) {
  run(state, [](const GraspGeometry& g) { return robustness_upper_bound(g, {}); });
}

// ---- Ranking the hypotheses of an 11-object pile with bounds (issue 3 target: <= 5 ms) ----
// The planner (framework/src/planner.cpp) ranks one object's hypotheses by the index's cheap
// upper bound, then evaluates exactly in bound order until the bound cannot beat the best so
// far. Here: 11 synthetic objects (boxes and cylinders of plausible size, density 500 kg/m^3 as
// in configs/plan_paper.yaml), pinch hypotheses from parallel lines every 5 mm and every 10 deg
// over the top-view contour (the parallel_lines sampler's defaults), contacts 20 mm below the
// top, the 85 mm stroke filter, E in the grasp frame. All 11 objects are ranked (the planner
// stops at the first object with a feasible grasp, so this is its worst case).
using synthetic_pile::pile_hypotheses;

struct RankStats {
  std::size_t hypotheses = 0, exact = 0;
};

// One planner pass over the pile: bounds, sort, exact evaluation until the bound cannot win.
// rebound: before each exact evaluation, tighten the candidate's bound with the binding normals
// found since the sort (min of two valid upper bounds is one), and skip it if it cannot win.
RankStats rank_pile(const std::vector<std::vector<pilegrasp::GraspWrenchInput>>& pile, bool rebound) {
  ContactModel model;
  WrenchBox box;
  box.frame = BoxFrame::Grasp;
  std::vector<Vec6> recent;  // binding normals of grasps already evaluated (<= 8, as the plugin)
  RankStats st;
  for (const auto& hyps : pile) {
    std::vector<GraspGeometry> geo;
    geo.reserve(hyps.size());
    std::vector<std::pair<double, std::size_t>> order;
    std::vector<Vec6> dirs;
    for (std::size_t i = 0; i < hyps.size(); ++i) {
      geo.push_back(build_geometry(hyps[i], model, box));
      dirs.clear();
      for (const Vec6& n : recent) dirs.push_back(direction_from_box_frame(geo.back(), n));
      order.emplace_back(robustness_upper_bound(geo.back(), dirs), i);
    }
    std::stable_sort(order.begin(), order.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
    double best = -kInf;
    for (const auto& [bound, i] : order) {
      if (bound < best - 1e-9) break;
      if (rebound && best > -kInf) {
        dirs.clear();
        for (const Vec6& n : recent) dirs.push_back(direction_from_box_frame(geo[i], n));
        if (robustness_upper_bound(geo[i], dirs) < best - 1e-9) continue;
      }
      const RobustnessResult r = equilibrium_robustness(geo[i], Method::Fast);
      ++st.exact;
      if (r.case_name == "inside") {
        recent.insert(recent.begin(), direction_in_box_frame(geo[i], r.binding_normal));
        if (recent.size() > 8) recent.pop_back();
      }
      best = std::max(best, r.s);
    }
    st.hypotheses += hyps.size();
  }
  return st;
}

const std::vector<std::vector<pilegrasp::GraspWrenchInput>>& pile() {
  static const auto p = pile_hypotheses();
  return p;
}

// The library's RobustnessRanker: bounds from remembered binding normals, exact evaluation with
// early exit once s < best is proven. A fresh ranker per pass (no memory from the previous pass).
RankStats rank_pile_ranker(const std::vector<std::vector<pilegrasp::GraspWrenchInput>>& pile, std::size_t& early) {
  ContactModel model;
  WrenchBox box;
  box.frame = BoxFrame::Grasp;
  RobustnessRanker ranker(model, box);
  RankStats st;
  early = 0;
  for (const auto& hyps : pile) {
    const RankingOutcome o = ranker.rank(hyps);
    st.exact += o.exact;
    early += o.early_exits;
    st.hypotheses += hyps.size();
  }
  return st;
}

void BM_rank_pile_with_bounds(benchmark::State& state) {
  RankStats st;
  std::size_t early = 0;
  for (auto _ : state) st = state.range(0) == 2 ? rank_pile_ranker(pile(), early) : rank_pile(pile(), state.range(0) != 0);
  state.counters["hypotheses"] = static_cast<double>(st.hypotheses);
  state.counters["exact_evaluations"] = static_cast<double>(st.exact);
  state.counters["early_exits"] = static_cast<double>(early);
}
// arg 0: the planner's loop as written (bound from the plugin's probes, then exact evaluations);
// arg 1: the same with re-bounding before each exact evaluation; arg 2: RobustnessRanker.
BENCHMARK(BM_rank_pile_with_bounds)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

// arg 0 = fast, 1 = qhull_reference
BENCHMARK(BM_equilibrium_robustness)->Arg(0)->Unit(benchmark::kMicrosecond)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_equilibrium_robustness)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(16)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_scaling_factor)->Arg(0)->Unit(benchmark::kMicrosecond)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_scaling_factor)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(16)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_ferrari_canny)->Arg(0)->Unit(benchmark::kMicrosecond)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_ferrari_canny)->Arg(1)->Unit(benchmark::kMicrosecond)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_net_force)->Unit(benchmark::kMicrosecond)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_robustness_upper_bound)->Unit(benchmark::kMicrosecond)->Repetitions(3)->ReportAggregatesOnly(true);

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

template <class F>
double per_grasp_median_us(F&& f) {
  std::vector<double> t;
  for (const golden::Case& c : pool()) {
    const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(f(g));
    t.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  return median(t);
}

void print_ratios() {
  std::printf("\nper-grasp medians over %zu random pinch grasps (E at the weight), same binary:\n", pool().size());
  std::printf("%-24s %14s %14s %10s\n", "index", "fast [us]", "reference [us]", "ratio");
  auto row = [](const char* name, auto fast, auto ref) {
    const double f = per_grasp_median_us(fast), r = per_grasp_median_us(ref);
    std::printf("%-24s %14.1f %14.1f %10.1f\n", name, f, r, r / f);
  };
  row("equilibrium_robustness", [](const GraspGeometry& g) { return equilibrium_robustness(g, Method::Fast).s; },
      [](const GraspGeometry& g) { return equilibrium_robustness(g, Method::QhullReference).s; });
  row("scaling_factor", [](const GraspGeometry& g) { return scaling_factor(g, Method::Fast); },
      [](const GraspGeometry& g) { return scaling_factor(g, Method::QhullReference); });
  row("ferrari_canny", [](const GraspGeometry& g) { return ferrari_canny_l1(g, Method::Fast); },
      [](const GraspGeometry& g) { return ferrari_canny_l1(g, Method::QhullReference); });
  std::printf("%-24s %14.1f\n", "net_force (GLPK)", per_grasp_median_us([](const GraspGeometry& g) { return net_force(g).value; }));
  std::printf("%-24s %14.1f\n", "upper bound of s", per_grasp_median_us([](const GraspGeometry& g) { return robustness_upper_bound(g, {}); }));
  // Ranking one object's hypotheses (the planner stops at the first object with a feasible grasp).
  std::vector<double> per_object;
  std::size_t exact = 0;
  for (const auto& hyps : pile()) {
    const std::vector<std::vector<pilegrasp::GraspWrenchInput>> one{hyps};
    const auto t0 = std::chrono::steady_clock::now();
    exact += rank_pile(one, false).exact;
    per_object.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("ranking one object with bounds: median %.1f ms over 11 objects (%zu hypotheses, %zu exact evaluations in all)\n",
              median(per_object), [] { std::size_t n = 0; for (const auto& h : pile()) n += h.size(); return n; }(), exact);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  // PILEGRASP_BENCH_NO_RATIOS=1 skips the same-binary table (it re-runs the slow reference).
  if (!std::getenv("PILEGRASP_BENCH_NO_RATIOS")) print_ratios();
  return 0;
}
