// bench_quality: per-grasp time of each index and method on random pinch grasps (issue 3).
// After the Google Benchmark runs, prints per-grasp medians of fast and qhull_reference on the
// same grasps and their ratio, measured in this binary.
#include <benchmark/benchmark.h>

#include "random_grasps.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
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
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  print_ratios();
  return 0;
}
