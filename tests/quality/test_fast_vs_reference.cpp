// `fast` equals `qhull_reference` on random grasps (issue 3): |ds| <= 1e-6 N, k and eps
// relative 1e-8. The count defaults to 1000 (inside, outside and degenerate cases in turn);
// PILEGRASP_QUALITY_EQUIVALENCE_GRASPS overrides it (the reference costs ~0.1-0.7 s a grasp).
#include <catch2/catch.hpp>

#include "random_grasps.hpp"

#include <cmath>
#include <cstdlib>
#include <random>

using namespace pilegrasp::quality;

TEST_CASE("fast equals qhull_reference on random grasps", "[quality][equivalence]") {
  int count = 1000;
  if (const char* env = std::getenv("PILEGRASP_QUALITY_EQUIVALENCE_GRASPS")) count = std::atoi(env);
  std::mt19937_64 rng(0x5eed'2019);
  int cases[3] = {0, 0, 0};
  for (int i = 0; i < count; ++i) {
    const auto kind = static_cast<random_grasps::Kind>(i % 3);
    const golden::Case c = random_grasps::make_case(rng, kind);
    const GraspGeometry g = build_geometry(c.grasp, c.model, c.box);
    INFO("grasp " << i);
    const int rank = contact_set_rank(g, Method::Fast);
    REQUIRE(rank == contact_set_rank(g, Method::QhullReference));
    HalfSpaces fast_h, ref_h;
    if (rank == 6) {
      fast_h = contact_set_facets(g, Method::Fast);
      ref_h = contact_set_facets(g, Method::QhullReference);
    }
    const RobustnessResult a = equilibrium_robustness(g, Method::Fast, rank == 6 ? &fast_h : nullptr);
    const RobustnessResult b = equilibrium_robustness(g, Method::QhullReference, rank == 6 ? &ref_h : nullptr);
    CHECK(a.case_name == b.case_name);
    CHECK(a.s == Approx(b.s).margin(1e-6).epsilon(0));
    const double ka = scaling_factor(g, Method::Fast, rank == 6 ? &fast_h : nullptr);
    const double kb = scaling_factor(g, Method::QhullReference, rank == 6 ? &ref_h : nullptr);
    CHECK(ka == Approx(kb).epsilon(1e-8).margin(1e-12));
    const double ea = ferrari_canny_l1(g, Method::Fast);
    const double eb = ferrari_canny_l1(g, Method::QhullReference);
    CHECK(ea == Approx(eb).epsilon(1e-8).margin(1e-12));
    if (b.case_name == "inside") ++cases[0];
    if (b.case_name == "outside") ++cases[1];
    if (b.case_name == "degenerate") ++cases[2];
  }
  WARN("equivalence over " << count << " grasps: " << cases[0] << " inside, " << cases[1] << " outside, " << cases[2]
                           << " degenerate");
  if (count >= 30) {
    CHECK(cases[0] > 0);
    CHECK(cases[1] > 0);
    CHECK(cases[2] > 0);
  }
}
