// The `pilegrasp` host: global options, then one registered subcommand.
// Exit status: 0 ok, 1 runtime failure, 2 bad input or configuration.
#include "command.hpp"

#include <pilegrasp/status.hpp>
#include <pilegrasp/version.hpp>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <string>

#if defined(PILEGRASP_WITH_MIMALLOC)
#include <mimalloc.h>
#endif

namespace {
/// Which allocator serves this process's malloc (cmake option PILEGRASP_MIMALLOC), checked on a
/// real block: linking mimalloc only helps when its symbols are the ones bound.
std::string allocator_in_use() {
#if defined(PILEGRASP_WITH_MIMALLOC)
  const int v = mi_version();
  const std::string name = "mimalloc " + std::to_string(v / 100) + "." + std::to_string(v / 10 % 10) + "." + std::to_string(v % 10);
  void* block = std::malloc(64);
  const bool serves_malloc = mi_is_in_heap_region(block);
  std::free(block);
  return serves_malloc ? name : name + " linked, but malloc is not served by it";
#else
  return "the C library's malloc";
#endif
}
}  // namespace

int main(int argc, char** argv) {
  using namespace pilegrasp;
  // Logs go to stderr so that --json output on stdout stays parseable.
  spdlog::set_default_logger(spdlog::stderr_color_mt("pilegrasp"));
  spdlog::set_pattern("[%l] %v");

  CLI::App root{"pilegrasp: model-based grasping of unknown objects from a random pile"};
  root.require_subcommand(0, 1);
  app::GlobalOptions globals;
  root.set_version_flag("--version", std::string("pilegrasp ") + PILEGRASP_VERSION_STRING + "\nallocator: " + allocator_in_use());
  root.add_option("--log-level", globals.log_level, "trace|debug|info|warn|error|off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  root.add_option("--plugin-path", globals.plugin_paths, "extra plugin folder (searched first)");

  int exit_code = 0;
  auto set_exit = [&exit_code](int c) { exit_code = c; };
  auto commands = app::registered_commands();
  std::sort(commands.begin(), commands.end(), [](auto& a, auto& b) { return a.first < b.first; });
  for (auto& [name, setup] : commands) setup(root, globals, set_exit);
  root.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(globals.log_level)); });

  try {
    root.parse(argc, argv);
    if (root.get_subcommands().empty()) {
      std::cout << root.help();
      return 2;
    }
  } catch (const CLI::ParseError& e) {
    const int code = root.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const ConfigError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const PluginLoadError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
