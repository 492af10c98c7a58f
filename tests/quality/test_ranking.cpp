// RobustnessRanker (bounds + early-exit exact evaluation) picks the same grasp as evaluating every
// hypothesis exactly, on the synthetic 11-object pile of bench_quality (issue 3).
#include <catch2/catch.hpp>

#include "synthetic_pile.hpp"

#include <pilegrasp/quality/quality.hpp>

#include <algorithm>
#include <cmath>

using namespace pilegrasp::quality;

TEST_CASE("ranking with bounds equals exhaustive exact evaluation on a synthetic pile", "[quality][ranking]") {
  const auto pile = synthetic_pile::pile_hypotheses();
  ContactModel model;
  WrenchBox box;
  box.frame = BoxFrame::Grasp;
  RobustnessRanker ranker(model, box);  // one ranker for the whole pile: memory carries over
  std::size_t exact = 0, total = 0, unique_checked = 0;
  for (std::size_t o = 0; o < pile.size(); ++o) {
    const auto& hyps = pile[o];
    INFO("object " << o);
    std::vector<double> s(hyps.size());
    for (std::size_t i = 0; i < hyps.size(); ++i) s[i] = equilibrium_robustness(build_geometry(hyps[i], model, box), Method::Fast).s;
    const auto arg = static_cast<std::size_t>(std::max_element(s.begin(), s.end()) - s.begin());
    std::vector<double> sorted = s;
    std::sort(sorted.rbegin(), sorted.rend());
    const RankingOutcome r = ranker.rank(hyps);
    REQUIRE(r.best >= 0);
    // Both values are exact to the method's accuracy (|ds| <= 1e-6 N against the reference).
    CHECK(r.result.s == Approx(s[arg]).margin(1e-6));
    CHECK(s[static_cast<std::size_t>(r.best)] == Approx(s[arg]).margin(1e-6));
    // A unique maximum (runner-up more than 1e-6 N below) must be the very same hypothesis.
    if (sorted.size() > 1 && sorted[0] - sorted[1] > 1e-6) {
      CHECK(static_cast<std::size_t>(r.best) == arg);
      ++unique_checked;
    }
    exact += r.exact;
    total += hyps.size();
    CHECK(r.exact + r.early_exits + r.bounded_out <= hyps.size());
  }
  WARN("ranking: " << exact << " exact evaluations for " << total << " hypotheses; " << unique_checked
                   << " objects with a unique maximum checked by index");
  CHECK(unique_checked >= 5);  // the pile has both unique maxima and symmetric ties
  CHECK(exact < total / 10);   // the bounds must actually prune
}
