#include <catch2/catch.hpp>

#include "test_util.hpp"

#include <nlohmann/json.hpp>

using test_util::run_cli;
using test_util::TempDir;

namespace {
const std::string kEnv = std::string("PILEGRASP_PLUGIN_PATH=") + TEST_PLUGINS_GOOD;
}

TEST_CASE("cli: --version and usage errors") {
  auto v = run_cli("--version");
  CHECK(v.code == 0);
  CHECK(v.out.find("pilegrasp 0.") != std::string::npos);
#if defined(PILEGRASP_WITH_MIMALLOC)
  // This test is linked as the host is; the host's own check on a block it allocated.
  CHECK(v.out.find("allocator: mimalloc 2.") != std::string::npos);
  CHECK(v.out.find("not served") == std::string::npos);
#else
  CHECK(v.out.find("allocator: the C library's malloc") != std::string::npos);
#endif
  CHECK(run_cli("no-such-command").code == 2);
  CHECK(run_cli("validate").code == 2);  // missing CONFIG
}

TEST_CASE("cli: plugins --json lists every plugin with its schema") {
  auto r = run_cli("plugins --json", kEnv);
  REQUIRE(r.code == 0);
  auto j = nlohmann::json::parse(r.out);
  REQUIRE(j.contains("plugins"));
  bool found = false;
  for (const auto& p : j["plugins"]) {
    for (const char* key : {"kind", "name", "version", "library", "build_info", "parameters"}) REQUIRE(p.contains(key));
    for (const char* key : {"compiler", "cplusplus", "glibcxx_use_cxx11_abi", "eigen_max_align_bytes", "framework_version"})
      REQUIRE(p["build_info"].contains(key));
    if (p["name"] == "test_index") {
      found = true;
      CHECK(p["kind"] == "RobustnessIndex");
      const auto& param = p["parameters"][0];
      for (const char* key : {"name", "type", "default", "min", "max", "choices", "unit", "description", "required"})
        REQUIRE(param.contains(key));
      CHECK(param["name"] == "value");
      CHECK(param["default"] == 10.0);
      CHECK(param["unit"] == "N");
      CHECK(param["required"] == false);
    }
  }
  CHECK(found);
}

TEST_CASE("cli: validate accepts a good config and reports a misspelt key as FILE:LINE:COL with exit 2") {
  TempDir d;
  auto good = d.write("good.yaml", "pipeline:\n  index: { plugin: test_index }\n");
  auto ok = run_cli("validate " + good, kEnv);
  CHECK(ok.code == 0);
  auto bad = d.write("bad.yaml", "pipeline:\n  index: { plugin: test_index, params: { valu: 1 } }\n");
  auto r = run_cli("validate " + bad, kEnv);
  CHECK(r.code == 2);
  CHECK(r.err.rfind(bad + ":2:42: ", 0) == 0);
  auto s = run_cli("validate " + good + " --set pipeline.index.params.value=oops", kEnv);
  CHECK(s.code == 2);
  CHECK(s.err.rfind("--set pipeline.index.params.value=oops: ", 0) == 0);
  auto missing = run_cli("validate " + d.path().string() + "/none.yaml", kEnv);
  CHECK(missing.code == 2);
  CHECK(missing.err.find("cannot open") != std::string::npos);
}
