// `pilegrasp plan` end to end (issue 5 §7): a rendered frame written as PNGs + camera.yaml,
// the host binary run on it with the paper's single-frame config, plan.json checked against
// the documented schema and against the scene's geometry.
#include <catch2/catch.hpp>

#include "frame_io.hpp"
#include "synthetic_scene.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;
using nlohmann::json;
namespace pt = pilegrasp::testing;

namespace {

struct PlanRun {
  int status = -1;
  json doc;
  fs::path dir;
};

PlanRun run_plan(const std::vector<pt::Shape>& shapes, const std::string& name, const std::string& extra = "") {
  PlanRun r;
  r.dir = fs::path(PILEGRASP_BINARY_DIR) / "tests" / "pipeline" / ("plan_cli_" + name);
  fs::remove_all(r.dir);
  const pt::RenderedScene scene = pt::render(shapes, pt::overhead_camera(0.7));
  pilegrasp::app::write_rgbd((r.dir / "in").string(), "frame", scene.frame);
  const std::string cmd = std::string(PILEGRASP_BINARY_DIR) + "/bin/pilegrasp plan --config " + PILEGRASP_SOURCE_DIR +
                          "/configs/plan_paper.yaml --color " + (r.dir / "in/frame_color.png").string() + " --depth " +
                          (r.dir / "in/frame_depth.png").string() + " --camera " + (r.dir / "in/camera.yaml").string() +
                          " --out " + (r.dir / "out").string() + " " + extra + " > " + (r.dir / "stdout.txt").string() + " 2>&1";
  r.status = std::system(cmd.c_str());
  std::ifstream f(r.dir / "out/plan.json");
  if (f) r.doc = json::parse(f);
  return r;
}

}  // namespace

TEST_CASE("pilegrasp plan: one frame in, plan.json and overlay.png out", "[cli][plan]") {
  // An isolated box and two touching boxes (issue 5 §Tests): the isolated one is chosen.
  const std::vector<pt::Shape> shapes = {pt::make_box(-0.12, 0.0, 0.04, 0.06, 0.05, 0.0, {200, 60, 40}),
                                         pt::make_box(0.08, 0.0, 0.04, 0.06, 0.05, 0.0, {40, 60, 200}),
                                         pt::make_box(0.12, 0.0, 0.04, 0.06, 0.05, 0.0, {220, 200, 40})};
  const PlanRun r = run_plan(shapes, "three_boxes");
  REQUIRE(r.status == 0);
  REQUIRE(r.doc.is_object());
  CHECK(fs::file_size(r.dir / "out/overlay.png") > 1000);
  REQUIRE(r.doc["objects"].size() == 3);
  const std::size_t n = r.doc["objects"].size();
  // The interference matrix is N x N with ones on the diagonal.
  const json& m = r.doc["interference"]["matrix"];
  REQUIRE(m.size() == n);
  for (std::size_t i = 0; i < n; ++i) {
    REQUIRE(m[i].size() == n);
    CHECK(m[i][i] == 1);
  }
  for (const char* stage : {"segment", "sample", "filter", "interference", "robustness", "total"})
    CHECK(r.doc["timings_ms"][stage].get<double>() >= 0.0);
  // Every hypothesis carries either its filter reason or a score.
  REQUIRE(!r.doc["hypotheses"].empty());
  for (const json& h : r.doc["hypotheses"]) CHECK((h["rejected_reason"].is_string() || h["interference_score"].is_number()));
  REQUIRE(r.doc["chosen"].is_object());
  const json& c = r.doc["chosen"];
  // The isolated box at x = -0.12 (its centroid within 5 mm: a 0.7 m view at 1.3 mm per pixel).
  CHECK(c["x"].get<double>() == Approx(-0.12).margin(0.005));
  CHECK(c["y"].get<double>() == Approx(0.0).margin(0.02));
  CHECK(c["width"].get<double>() > 0.03);
  CHECK(c["width"].get<double>() < 0.065);
  CHECK(c["index"]["name"] == "equilibrium_robustness");
  CHECK(c["index"]["value"].get<double>() > 0.0);
  // The pixel is the grasp centre (at grasp height z) projected by the overhead camera, whose
  // image x runs along table x: u = cx + f x / (0.7 - z).
  const double u = c["pixel"][0].get<double>();
  CHECK(u == Approx(319.5 + 525.0 * c["x"].get<double>() / (0.7 - c["z"].get<double>())).margin(3.0));
  CHECK(r.doc["fallback_segmentation"] == false);
}

TEST_CASE("pilegrasp plan: an empty table is a normal result with a reason", "[cli][plan]") {
  const PlanRun r = run_plan({}, "empty");
  REQUIRE(r.status == 0);
  CHECK(r.doc["objects"].empty());
  CHECK(r.doc["chosen"].is_null());
  CHECK(r.doc["reason"].get<std::string>().find("no objects") != std::string::npos);
}
