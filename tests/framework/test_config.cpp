#include <catch2/catch.hpp>

#include "test_util.hpp"

#include <pilegrasp/config.hpp>

using namespace pilegrasp;
using test_util::TempDir;

namespace {

const PluginRegistry& registry() {
  static PluginRegistry reg = [] {
    PluginRegistry r({TEST_PLUGINS_GOOD});
    r.scan();
    return r;
  }();
  return reg;
}

// Loads and returns the ConfigError's where() and message, or fails the test.
std::pair<std::string, std::string> error_of(const std::string& path, const std::vector<std::string>& sets = {}) {
  try {
    (void)load_config(path, sets, registry());
  } catch (const ConfigError& e) {
    return {e.where(), e.what()};
  }
  FAIL("expected a ConfigError for " << path);
  return {};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const char* kGood = R"(pipeline:
  segmenter: { plugin: test_segmenter }
  sampler:
    plugin: test_sampler
    params: { per_object: 4 }
  filters:
    - { plugin: test_width_filter, params: { max_width: 0.05 } }
  index: { plugin: test_index, params: { value: 7.5 } }
loop:
  max_attempts: 12
)";

}  // namespace

TEST_CASE("config: a valid file loads with defaults filled in") {
  TempDir d;
  auto cfg = load_config(d.write("good.yaml", kGood), {}, registry());
  REQUIRE(cfg.sampler);
  CHECK(cfg.sampler->params.get_int("per_object") == 4);
  CHECK(cfg.index->params.get_double("value") == 7.5);
  CHECK(cfg.index->params.get_double("bound_slack") == 1.0);  // default
  REQUIRE(cfg.filters.size() == 1);
  CHECK(cfg.filters[0].params.get_double("max_width") == 0.05);
  CHECK(cfg.loop.max_attempts == 12);
  CHECK(cfg.loop.wait_for_objects_s == 2.0);
}

TEST_CASE("config: YAML syntax error gives file:line:col") {
  TempDir d;
  auto p = d.write("bad.yaml", "pipeline:\n  segmenter: { plugin: test_segmenter\n");
  auto [where, msg] = error_of(p);
  CHECK(contains(where, p + ":"));
  CHECK(contains(msg, "YAML syntax error"));
}

TEST_CASE("config: misspelt top-level key") {
  TempDir d;
  auto p = d.write("c.yaml", std::string(kGood) + "lop:\n  max_attempts: 3\n");
  auto [where, msg] = error_of(p);
  CHECK(where == p + ":11:1");
  CHECK(contains(msg, "unknown key 'lop'"));
  CHECK(contains(msg, "did you mean 'loop'"));
}

TEST_CASE("config: unknown key inside a plugin's params") {
  TempDir d;
  auto p = d.write("c.yaml", "pipeline:\n  index:\n    plugin: test_index\n    params:\n      valeu: 3\n");
  auto [where, msg] = error_of(p);
  CHECK(where == p + ":5:7");
  CHECK(contains(msg, "unknown key 'valeu'"));
  CHECK(contains(msg, "did you mean 'value'"));
}

TEST_CASE("config: unknown pipeline step and unknown plugin-selection key") {
  TempDir d;
  auto p = d.write("c.yaml", "pipeline:\n  segmentr: { plugin: test_segmenter }\n");
  CHECK(error_of(p).first == p + ":2:3");
  auto q = d.write("q.yaml", "pipeline:\n  segmenter: { plugin: test_segmenter, parms: {} }\n");
  auto [where, msg] = error_of(q);
  CHECK(where == q + ":2:40");
  CHECK(contains(msg, "did you mean 'params'"));
}

TEST_CASE("config: missing required parameter") {
  TempDir d;
  auto p = d.write("c.yaml", "pipeline:\n  sampler:\n    plugin: test_schema_sampler\n    params:\n      mode: exact\n");
  auto [where, msg] = error_of(p);
  CHECK(where == p + ":5:7");
  CHECK(contains(msg, "missing required parameter 'spacing'"));
}

TEST_CASE("config: wrong type") {
  TempDir d;
  auto p = d.write("c.yaml", "pipeline:\n  index: { plugin: test_index, params: { value: high } }\n");
  auto [where, msg] = error_of(p);
  CHECK(where == p + ":2:49");
  CHECK(contains(msg, "expected number, got 'high'"));
  auto q = d.write("q.yaml", "pipeline:\n  sampler: { plugin: test_sampler, params: { per_object: 2.5 } }\n");
  auto [w2, m2] = error_of(q);
  CHECK(w2 == q + ":2:58");
  CHECK(contains(m2, "expected an integer"));
}

TEST_CASE("config: out of range") {
  TempDir d;
  auto p = d.write("c.yaml", "loop:\n  max_attempts: 0\n");
  auto [where, msg] = error_of(p);
  CHECK(where == p + ":2:17");
  CHECK(contains(msg, "below the minimum 1"));
}

TEST_CASE("config: unknown plugin name and wrong plugin kind") {
  TempDir d;
  auto p = d.write("c.yaml", "pipeline:\n  segmenter:\n    plugin: test_segmentr\n");
  auto [where, msg] = error_of(p);
  CHECK(where == p + ":3:13");
  CHECK(contains(msg, "unknown Segmenter plugin 'test_segmentr'"));
  CHECK(contains(msg, "did you mean 'test_segmenter'"));
  auto q = d.write("q.yaml", "pipeline:\n  index: { plugin: test_segmenter }\n");
  auto [w2, m2] = error_of(q);
  CHECK(w2 == q + ":2:20");
  CHECK(contains(m2, "is a Segmenter, but pipeline.index needs a RobustnessIndex"));
}

TEST_CASE("config: word choices and union types") {
  TempDir d;
  auto base = std::string("pipeline:\n  sampler:\n    plugin: test_schema_sampler\n    params:\n      spacing: 0.005\n");
  CHECK_NOTHROW(load_config(d.write("a.yaml", base + "      box: weight\n"), {}, registry()));
  auto cfg = load_config(d.write("b.yaml", base + "      box: [0, 0, -4.9, 0, 0, 0]\n"), {}, registry());
  CHECK(cfg.sampler->params.get_doubles("box")[2] == Approx(-4.9));
  auto c = d.write("c.yaml", base + "      box: [0, 0, -4.9]\n");
  auto [w, m] = error_of(c);
  CHECK(w == c + ":6:12");
  CHECK(contains(m, "must have 6 numbers"));
  auto e = d.write("e.yaml", base + "      box: heavy\n");
  CHECK(contains(error_of(e).second, "'heavy' is not one of: weight"));
  auto f = d.write("f.yaml", base + "      mode: slow\n");
  auto [wf, mf] = error_of(f);
  CHECK(wf == f + ":6:13");
  CHECK(contains(mf, "is not one of: fast, exact"));
}

TEST_CASE("config: --set overrides a value and its errors name the argument") {
  TempDir d;
  auto p = d.write("good.yaml", kGood);
  auto cfg = load_config(p, {"pipeline.index.params.value=0.5", "loop.max_attempts=3"}, registry());
  CHECK(cfg.index->params.get_double("value") == 0.5);
  CHECK(cfg.loop.max_attempts == 3);
  auto [where, msg] = error_of(p, {"pipeline.index.params.value=abc"});
  CHECK(where == "--set pipeline.index.params.value=abc");
  CHECK(contains(msg, "expected number"));
  auto [w2, m2] = error_of(p, {"pipeline.index.params.vale=1"});
  CHECK(w2 == "--set pipeline.index.params.vale=1");
  CHECK(contains(m2, "unknown key 'vale'"));
  CHECK(error_of(p, {"novalue"}).first == "--set novalue");
}

TEST_CASE("config: extends merges maps, replaces lists and scalars, and reports the right file") {
  TempDir d;
  d.write("base/base.yaml", kGood);
  auto child = d.write("child.yaml",
                       "extends: base/base.yaml\npipeline:\n  index: { plugin: test_index, params: { bound_slack: 3 } }\n"
                       "  filters: []\nloop:\n  max_attempts: 5\n");
  auto cfg = load_config(child, {}, registry());
  CHECK(cfg.index->params.get_double("bound_slack") == 3);
  CHECK(cfg.index->params.get_double("value") == 7.5);   // merged from the base
  CHECK(cfg.filters.empty());                            // list replaced
  CHECK(cfg.loop.max_attempts == 5);
  CHECK(cfg.sampler->params.get_int("per_object") == 4); // untouched base section

  // An error inside the base file names the base file.
  auto bad_base = d.write("bad/base.yaml", "loop:\n  max_attempts: -1\n");
  auto bad_child = d.write("bad/child.yaml", "extends: base.yaml\npipeline:\n  segmenter: { plugin: test_segmenter }\n");
  CHECK(error_of(bad_child).first == bad_base + ":2:17");
  // And an error in the child names the child.
  auto child2 = d.write("child2.yaml", "extends: base/base.yaml\nloop:\n  max_attempt: 5\n");
  CHECK(error_of(child2).first == child2 + ":3:3");
}

TEST_CASE("config: extends cycles are rejected") {
  TempDir d;
  auto a = d.write("a.yaml", "extends: b.yaml\n");
  d.write("b.yaml", "extends: a.yaml\n");
  auto [where, msg] = error_of(a);
  CHECK(contains(where, "b.yaml:1:10"));
  CHECK(contains(msg, "extends cycle"));
  auto missing = d.write("m.yaml", "extends: nowhere.yaml\n");
  auto [w2, m2] = error_of(missing);
  CHECK(w2 == missing + ":1:10");
  CHECK(contains(m2, "cannot open"));
}

TEST_CASE("config: gripper description files are validated with their own locations") {
  TempDir d;
  d.write("grippers/g.yaml", "name: test\nmax_stroke: 0.085\nfinger_thickness: 0.01\napproach_clearance: 0.004\n");
  auto cfg = load_config(d.write("c.yaml", "gripper: grippers/g.yaml\n"), {}, registry());
  REQUIRE(cfg.gripper);
  CHECK(cfg.gripper->max_stroke == 0.085);
  CHECK(cfg.gripper->interference_distance == Approx(0.014));  // thickness + clearance
  auto bad = d.write("grippers/bad.yaml", "name: test\nmax_strok: 0.085\n");
  auto [where, msg] = error_of(d.write("c2.yaml", "gripper: grippers/bad.yaml\n"));
  CHECK(where == bad + ":2:1");
  CHECK(contains(msg, "did you mean 'max_stroke'"));
  auto inverted = d.write("grippers/inv.yaml", "min_stroke: 0.09\nmax_stroke: 0.085\n");
  CHECK(contains(error_of(d.write("c3.yaml", "gripper: grippers/inv.yaml\n")).second, "larger than max_stroke"));
  (void)inverted;
}

TEST_CASE("config: plugin maps of later sections are validated like pipeline steps") {
  TempDir d;
  auto cfg = load_config(d.write("q.yaml", "quality:\n  indices:\n    s: { plugin: test_index }\n    t: { plugin: test_index, params: { value: 2 } }\n"),
                         {}, registry());
  REQUIRE(cfg.plugin_maps["quality.indices"].size() == 2);
  CHECK(cfg.plugin_maps["quality.indices"]["t"].params.get_double("value") == 2);
  auto bad = d.write("b.yaml", "quality:\n  indices:\n    s: { plugin: test_index, params: { value: x } }\n");
  CHECK(error_of(bad).first == bad + ":3:47");
}
