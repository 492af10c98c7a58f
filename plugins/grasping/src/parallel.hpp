#pragma once
// Deterministic parallel loops for the grasping stages. The work is cut into blocks fixed by the
// input, never by the number of threads, and each block writes only its own outputs, so a result
// is the same bit for bit with one thread or many. oneTBB schedules the blocks (it is also
// OpenCV's parallel backend on Debian, so the process shares one thread pool); its default
// concurrency is the process's CPU affinity, and a tbb::global_control set by the caller limits it.
#include <pilegrasp/types.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstddef>
#include <numeric>
#include <string>
#include <vector>

namespace pilegrasp::grasping::detail {

/// Calls body(b) for every block b in [0, n_blocks), on the thread pool. An exception thrown by
/// a body reaches the caller (the first one, when several blocks throw).
template <class Body>
void for_each_block(std::size_t n_blocks, const Body& body) {
  if (n_blocks == 0) return;
  if (n_blocks == 1) {
    body(std::size_t{0});
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks, 1), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t b = range.begin(); b != range.end(); ++b) body(b);
  });
}

/// Where the runs of consecutive hypotheses with the same object and direction begin, with
/// hypotheses.size() appended: run r is [begins[r], begins[r + 1]). The sampler emits such runs
/// (object, then direction), and the grasping stages' per-direction caches and warm starts live
/// within one run, so runs are their parallel blocks.
inline std::vector<std::size_t> direction_runs(const std::vector<GraspHypothesis>& hypotheses) {
  std::vector<std::size_t> begins;
  for (std::size_t i = 0; i < hypotheses.size(); ++i)
    if (i == 0 || hypotheses[i].object_id != hypotheses[i - 1].object_id ||
        !(hypotheses[i].yaw_rad == hypotheses[i - 1].yaw_rad))
      begins.push_back(i);
  begins.push_back(hypotheses.size());
  return begins;
}

/// A filter's pass with per-run state: state = make_run(first hypothesis of the run), then
/// test(g, h, state) for every hypothesis g = hypotheses[h] of the run not rejected yet, run by
/// run on the thread pool; a non-empty reason it returns rejects g. Returns how many it rejected.
/// (What a run's hypotheses share, their object and direction, is worked out once per run.)
template <class MakeRun, class Test>
int reject_in_runs(std::vector<GraspHypothesis>& hypotheses, const MakeRun& make_run, const Test& test) {
  const std::vector<std::size_t> runs = direction_runs(hypotheses);
  std::vector<int> rejected_in_run(runs.size() - 1, 0);
  for_each_block(runs.size() - 1, [&](std::size_t run) {
    auto state = make_run(hypotheses[runs[run]]);
    for (std::size_t h = runs[run]; h < runs[run + 1]; ++h) {
      GraspHypothesis& g = hypotheses[h];
      if (g.rejected()) continue;
      std::string reason = test(g, h, state);
      if (reason.empty()) continue;
      g.rejected_reason = std::move(reason);
      ++rejected_in_run[run];
    }
  });
  return std::accumulate(rejected_in_run.begin(), rejected_in_run.end(), 0);
}

/// The same without per-run state: test(g, h).
template <class Test>
int reject_in_runs(std::vector<GraspHypothesis>& hypotheses, const Test& test) {
  return reject_in_runs(
      hypotheses, [](const GraspHypothesis&) { return 0; },
      [&](const GraspHypothesis& g, std::size_t h, int) { return test(g, h); });
}

/// cos and sin of a run's direction: every hypothesis of a run has the same yaw, bit for bit
/// (direction_runs), so these are the values each would compute for itself.
struct RunDirection {
  double c = 1, s = 0;
  explicit RunDirection(const GraspHypothesis& first) : c(std::cos(first.yaw_rad)), s(std::sin(first.yaw_rad)) {}
};

}  // namespace pilegrasp::grasping::detail
