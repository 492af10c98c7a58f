#pragma once
// Deterministic parallel loops for the grasping stages. The work is cut into blocks fixed by the
// input, never by the number of threads, and each block writes only its own outputs, so a result
// is the same bit for bit with one thread or many. oneTBB schedules the blocks (it is also
// OpenCV's parallel backend on Debian, so the process shares one thread pool); its default
// concurrency is the process's CPU affinity, and a tbb::global_control set by the caller limits it.
#include <pilegrasp/types.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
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

/// Hypotheses per block of the filters' parallel loops (and the object-row lookups): fixed, so
/// that the blocks depend on the input only. (A serial pass over a pile's hypotheses streams
/// 1.4 MB: about 18 us on this machine, which each filter paid on one thread to find its runs.)
inline constexpr std::size_t kHypothesisBlock = 64;

/// Whether two hypotheses belong to one run: the same object and direction (bit for bit). The
/// sampler emits such runs of consecutive hypotheses (object, then direction); the filters' per-run
/// state and the ranker's per-direction caches and warm starts live within one run, and runs are
/// the ranker's parallel blocks.
[[gnu::always_inline]] inline bool same_run(const GraspHypothesis& a, const GraspHypothesis& b) {
  return a.object_id == b.object_id && a.yaw_rad == b.yaw_rad;
}

/// A filter's pass with per-run state: test(g, h, state) for every hypothesis g = hypotheses[h]
/// not rejected yet, in fixed blocks of hypotheses on the thread pool; a non-empty reason it
/// returns rejects g. state = make_run(g') for some not-rejected hypothesis g' of g's run (the
/// first of the run within g's block), so make_run must depend only on what a run's hypotheses
/// share, their object and direction (and the object's grasp height). Returns how many it rejected.
template <class MakeRun, class Test>
int reject_in_runs(std::vector<GraspHypothesis>& hypotheses, const MakeRun& make_run, const Test& test) {
  const std::size_t n = hypotheses.size();
  const std::size_t n_blocks = (n + kHypothesisBlock - 1) / kHypothesisBlock;
  std::vector<int> rejected_in_block(n_blocks, 0);
  for_each_block(n_blocks, [&](std::size_t b) {
    const std::size_t end = std::min(n, (b + 1) * kHypothesisBlock);
    for (std::size_t run_begin = b * kHypothesisBlock; run_begin < end;) {
      std::size_t run_end = run_begin + 1;
      while (run_end < end && same_run(hypotheses[run_end], hypotheses[run_begin])) ++run_end;
      std::size_t h = run_begin;
      while (h < run_end && hypotheses[h].rejected()) ++h;
      if (h < run_end) {
        const auto state = make_run(hypotheses[h]);
        for (; h < run_end; ++h) {
          GraspHypothesis& g = hypotheses[h];
          if (g.rejected()) continue;
          std::string reason = test(g, h, state);
          if (reason.empty()) continue;
          g.rejected_reason = std::move(reason);
          ++rejected_in_block[b];
        }
      }
      run_begin = run_end;
    }
  });
  return std::accumulate(rejected_in_block.begin(), rejected_in_block.end(), 0);
}

/// The same without per-run state: test(g, h).
template <class Test>
int reject_in_runs(std::vector<GraspHypothesis>& hypotheses, const Test& test) {
  return reject_in_runs(
      hypotheses, [](const GraspHypothesis&) { return 0; },
      [&](const GraspHypothesis& g, std::size_t h, int) { return test(g, h); });
}

/// cos and sin of a run's direction: every hypothesis of a run has the same yaw, bit for bit
/// (same_run), so these are the values each would compute for itself.
struct RunDirection {
  double c = 1, s = 0;
  explicit RunDirection(const GraspHypothesis& first) : c(std::cos(first.yaw_rad)), s(std::sin(first.yaw_rad)) {}
};
/// reject_in_runs's make_run for filters whose per-run state is the direction alone.
inline const auto run_direction = [](const GraspHypothesis& first) { return RunDirection(first); };

}  // namespace pilegrasp::grasping::detail
