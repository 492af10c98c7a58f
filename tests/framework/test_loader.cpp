#include <catch2/catch.hpp>

#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/loader.hpp>

#include <string>

using namespace pilegrasp;

namespace {
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST_CASE("loader: a good plugin library is discovered with its metadata") {
  PluginRegistry reg({TEST_PLUGINS_GOOD});
  reg.scan();
  REQUIRE(reg.rejected().empty());
  const auto& p = reg.find(PluginKind::RobustnessIndex, "test_index");
  CHECK(p.entry.version == "1.0.0");
  CHECK(contains(p.library_path, "test_plugins.so"));
  CHECK(p.build_info == framework_build_info());
  REQUIRE(p.entry.schema.size() == 3);
  CHECK(p.entry.schema[0].name == "value");
  CHECK(p.entry.schema[0].unit == "N");
  // One library exports several factories.
  CHECK(reg.names_of_kind(PluginKind::Cell) == std::vector<std::string>{"test_cell"});
  CHECK(reg.names_of_kind(PluginKind::Camera) == std::vector<std::string>{"test_camera"});
}

TEST_CASE("loader: created objects keep their library loaded") {
  PluginHandle<RobustnessIndex> handle;
  long with_registry = 0;
  {
    PluginRegistry reg({TEST_PLUGINS_GOOD});
    reg.scan();
    Parameters params = Parameters::defaults(reg.find(PluginKind::RobustnessIndex, "test_index").entry.schema);
    handle = reg.create<RobustnessIndex>("test_index", params, PluginContext{"pipeline.index"});
    with_registry = handle.library_use_count();
    CHECK(with_registry >= 2);
  }
  // The registry (and its reference) is gone; the handle alone keeps the code mapped.
  CHECK(handle.library_use_count() == 1);
  GraspWrenchInput g;
  g.contacts = {{{-0.02, 0, 0}, {-1, 0, 0}}, {{0.02, 0, 0}, {1, 0, 0}}};
  auto r = handle->evaluate(g);
  CHECK(r.value == Approx(10.0));
  CHECK(handle->unit() == "N");
}

TEST_CASE("loader: a library without the factory symbol is rejected, naming the file") {
  PluginRegistry reg({TEST_PLUGINS_BAD});
  reg.scan();
  bool found = false;
  for (const auto& r : reg.rejected()) {
    if (contains(r.library_path, "no_manifest.so")) {
      found = true;
      CHECK(contains(r.reason, "pilegrasp_plugin_manifest"));
    }
  }
  CHECK(found);
}

TEST_CASE("loader: a build-info mismatch is refused with the mismatching fields") {
  PluginRegistry reg({TEST_PLUGINS_BAD});
  reg.scan();
  bool found = false;
  for (const auto& r : reg.rejected()) {
    if (contains(r.library_path, "wrong_build_info.so")) {
      found = true;
      CHECK(contains(r.reason, "build info mismatch"));
      CHECK(contains(r.reason, "compiler is gcc 4.8.5"));
      CHECK(contains(r.reason, "_GLIBCXX_USE_CXX11_ABI is 0"));
      CHECK(contains(r.reason, "framework version is 0.0.1"));
    }
  }
  CHECK(found);
  CHECK(reg.find_any("test_odd_kind") == nullptr);
  bool odd = false;
  for (const auto& r : reg.rejected()) odd = odd || (contains(r.library_path, "unknown_kind.so") && contains(r.reason, "unknown kind"));
  CHECK(odd);
}

TEST_CASE("loader: wrong kind names the kind the plugin has") {
  PluginRegistry reg({TEST_PLUGINS_GOOD});
  reg.scan();
  try {
    (void)reg.find(PluginKind::RobustnessIndex, "test_segmenter");
    FAIL("expected PluginLoadError");
  } catch (const PluginLoadError& e) {
    CHECK(contains(e.what(), "is a Segmenter, not a RobustnessIndex"));
    CHECK(contains(e.what(), "test_plugins.so"));
  }
}

TEST_CASE("loader: a plugin that throws in configure is reported with its file and message") {
  PluginRegistry reg({TEST_PLUGINS_GOOD});
  reg.scan();
  try {
    (void)reg.create<RobustnessIndex>("test_throwing_index", Parameters{}, PluginContext{"pipeline.index"});
    FAIL("expected PluginLoadError");
  } catch (const PluginLoadError& e) {
    CHECK(contains(e.what(), "test_plugins.so"));
    CHECK(contains(e.what(), "test_throwing_index"));
    CHECK(contains(e.what(), "cannot open calibration table"));
  }
}

TEST_CASE("loader: a failed lookup lists every path tried, missing ones marked") {
  PluginRegistry reg({"/nonexistent/pilegrasp/plugins", TEST_PLUGINS_GOOD, TEST_PLUGINS_BAD});
  reg.scan();
  try {
    (void)reg.find(PluginKind::Segmenter, "no_such_segmenter");
    FAIL("expected PluginLoadError");
  } catch (const PluginLoadError& e) {
    const std::string m = e.what();
    CHECK(contains(m, "no Segmenter plugin named 'no_such_segmenter'"));
    CHECK(contains(m, "/nonexistent/pilegrasp/plugins (missing)"));
    CHECK(contains(m, TEST_PLUGINS_GOOD));
    CHECK(contains(m, "known: test_segmenter"));
    CHECK(contains(m, "rejected"));
  }
}

TEST_CASE("loader: two plugins with one name is an error naming both files") {
  PluginRegistry reg({TEST_PLUGINS_GOOD, TEST_PLUGINS_DUP});
  try {
    reg.scan();
    FAIL("expected PluginLoadError");
  } catch (const PluginLoadError& e) {
    CHECK(contains(e.what(), "test_plugins.so"));
    CHECK(contains(e.what(), "duplicate.so"));
  }
}

TEST_CASE("loader: PILEGRASP_PLUGIN_PATH comes after config paths and before the defaults") {
  setenv("PILEGRASP_PLUGIN_PATH", "/env/a:/env/b", 1);
  auto paths = PluginRegistry::default_search_paths({"/config/x"});
  unsetenv("PILEGRASP_PLUGIN_PATH");
  REQUIRE(paths.size() >= 4);
  CHECK(paths[0] == "/config/x");
  CHECK(paths[1] == "/env/a");
  CHECK(paths[2] == "/env/b");
  CHECK(paths[3] == std::string(PILEGRASP_PLUGIN_BUILD_DIR));  // this test runs from the build tree
}
