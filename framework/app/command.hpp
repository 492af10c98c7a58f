#pragma once
// Subcommands of the `pilegrasp` host register themselves from their own .cpp file in
// framework/app/ (globbed by CMake), so adding a command touches no central list.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace pilegrasp::app {

struct GlobalOptions {
  std::string log_level = "info";
  std::vector<std::string> plugin_paths;  ///< --plugin-path (added before the config's)
};

/// `setup` adds a subcommand to `root`; its callback returns the exit status
/// (0 ok, 1 runtime failure, 2 bad input/config) through `set_exit`.
using CommandSetup = std::function<void(CLI::App& root, GlobalOptions& globals, std::function<void(int)> set_exit)>;

struct CommandRegistrar {
  CommandRegistrar(const char* name, CommandSetup setup);
};
std::vector<std::pair<std::string, CommandSetup>>& registered_commands();

}  // namespace pilegrasp::app

#define PILEGRASP_REGISTER_COMMAND(NAME, SETUP) \
  static ::pilegrasp::app::CommandRegistrar pilegrasp_command_registrar_##NAME(#NAME, SETUP)
