#include <catch2/catch.hpp>

#include "bench_metrics.hpp"
#include "test_util.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace pilegrasp::app;
using nlohmann::json;
using test_util::run_cli;
using test_util::TempDir;

namespace {

json pile(const std::string& variant, int k, int objects, int removed, int attempts, int successes, int failed, int doubles,
          bool cleared, int ghosts = 0) {
  return {{"variant", variant}, {"pile", k}, {"seed", 100 + k}, {"objects", objects}, {"removed", removed},
          {"attempts", attempts}, {"successes", successes}, {"failed", failed}, {"doubles", doubles},
          {"ghost_attempts", ghosts}, {"ghost_failures", ghosts}, {"contour_failures", failed - ghosts},
          {"pushed_out", 0}, {"left", objects - removed}, {"cleared", cleared},
          {"stop_reason", cleared ? "cleared" : "no_feasible_grasp"}, {"grasp_success", 0.0},
          {"plan_ms", {5.0 + k, 7.0}}, {"wall_s", 1.0}, {"attempt_outcomes", json::array()}};
}

std::vector<json> sample_piles() {
  return {pile("a", 0, 11, 11, 11, 11, 0, 0, true), pile("a", 1, 11, 11, 13, 11, 2, 0, true),
          pile("a", 2, 11, 9, 12, 9, 3, 0, false, 1), pile("b", 0, 11, 11, 12, 10, 1, 1, true),
          pile("b", 1, 11, 10, 14, 10, 4, 0, false), pile("b", 2, 11, 11, 11, 11, 0, 0, true)};
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("bench metrics: box plot with whiskers at 1.5 IQR") {
  auto b = box_stats({1, 2, 3, 4, 5, 6, 7, 8, 9, 100});
  CHECK(b.median == Approx(5.5));
  CHECK(b.q1 == Approx(3.25));
  CHECK(b.q3 == Approx(7.75));
  CHECK(b.whisker_high == Approx(9));  // 100 > 7.75 + 1.5 * 4.5
  CHECK(b.whisker_low == Approx(1));
  REQUIRE(b.outliers.size() == 1);
  CHECK(b.outliers[0] == 100);
}

TEST_CASE("bench metrics: the paper's definitions") {
  json s = summarize(sample_piles(), {"a", "b"}, 1, 500);
  const json& a = s["variants"]["a"];
  // Per pile: successes / (attempts + objects left): 11/11, 11/13, 9/(12+2).
  CHECK(a["grasp_success"].get<double>() == Approx((1.0 + 11.0 / 13 + 9.0 / 14) / 3));
  CHECK(a["grasp_success_pooled"].get<double>() == Approx(31.0 / 38));
  CHECK(a["piles_cleared"].get<double>() == Approx(2.0 / 3));
  CHECK(a["attempts_per_object"].get<double>() == Approx((11.0 / 11 + 13.0 / 11) / 2));  // cleared piles only
  CHECK(a["vgn_success"].get<double>() == Approx(31.0 / 36));
  CHECK(a["vgn_percent_cleared"].get<double>() == Approx(31.0 / 33));
  CHECK(a["failed_grasps"] == 5);
  CHECK(a["ghost_attempts"] == 1);
  CHECK(a["table1_objects_removed_per_pile"]["11"] == 2);
  CHECK(a["table1_objects_removed_per_pile"]["9"] == 1);
  CHECK(a["share_piles_ge9_removed"].get<double>() == Approx(1.0));
  CHECK(a["plan_ms_median"].get<double>() == Approx(7.0));
  const json& d = s["paired"]["a_vs_b"]["objects_removed"];
  CHECK(d["diff"].get<double>() == Approx((0 + 1 - 2) / 3.0));
  CHECK(d["ci_low"].get<double>() <= d["diff"].get<double>());
  CHECK(d["ci_high"].get<double>() >= d["diff"].get<double>());
  CHECK(d["n"] == 3);
}

TEST_CASE("bench-merge: shards merge to the same summary as one folder; the report renders in Chromium") {
  TempDir t;
  auto piles = sample_piles();
  auto write = [&](const std::string& dir, auto keep) {
    std::ostringstream o;
    for (const auto& p : piles)
      if (keep(p)) o << p.dump() << "\n";
    t.write(dir + "/piles.jsonl", o.str());
  };
  write("all", [](const json&) { return true; });
  write("s0", [](const json& p) { return p["pile"].get<int>() % 2 == 0; });
  write("s1", [](const json& p) { return p["pile"].get<int>() % 2 == 1; });
  const std::string root = t.path().string();
  REQUIRE(run_cli("bench-merge --out " + root + "/m_all " + root + "/all").code == 0);
  REQUIRE(run_cli("bench-merge --out " + root + "/m_sh " + root + "/s1 " + root + "/s0").code == 0);
  CHECK(slurp(t.path() / "m_all/summary.json") == slurp(t.path() / "m_sh/summary.json"));
  CHECK(slurp(t.path() / "m_all/piles.jsonl") == slurp(t.path() / "m_sh/piles.jsonl"));
  CHECK(run_cli("bench-merge --out " + root + "/x " + root + "/nothing_here").code == 2);

  const std::string report = (t.path() / "m_all/report.html").string();
  const std::string html = slurp(report);
  CHECK(html.find("<table id='summary'>") != std::string::npos);
  CHECK(html.find("Table 1") != std::string::npos);
  CHECK(html.find("<svg") != std::string::npos);

  const char* chromium = "/usr/bin/chromium";
  if (!std::filesystem::exists(chromium)) {
    WARN("chromium is not installed (scripts/install-deps installs it); skipping the rendering check");
    return;
  }
  const std::string png = root + "/shot.png";
  const std::string flags = " --headless --no-sandbox --disable-gpu --disable-background-networking --disable-component-update"
                            " --disable-sync --no-first-run --user-data-dir=" + root + "/chrome --window-size=1200,1600 ";
  const std::string cmd = std::string("timeout 120 ") + chromium + flags + "--screenshot=" + png + " file://" + report + " >/dev/null 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  cv::Mat img = cv::imread(png, cv::IMREAD_GRAYSCALE);
  REQUIRE(!img.empty());
  cv::Scalar mean, stddev;
  cv::meanStdDev(img, mean, stddev);
  CHECK(stddev[0] > 10.0);  // not a blank page: text, table borders and plots give contrast
  // The DOM as Chromium parsed it contains the tables.
  const std::string dom_file = root + "/dom.html";
  const std::string dump = std::string("timeout 120 ") + chromium + flags + "--dump-dom file://" + report + " >" + dom_file + " 2>/dev/null";
  REQUIRE(std::system(dump.c_str()) == 0);
  const std::string dom = slurp(dom_file);
  CHECK(dom.find("<table id=\"summary\">") != std::string::npos);
  CHECK(dom.find("paper (real robot)") != std::string::npos);
}
