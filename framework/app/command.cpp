#include "command.hpp"

namespace pilegrasp::app {

std::vector<std::pair<std::string, CommandSetup>>& registered_commands() {
  static std::vector<std::pair<std::string, CommandSetup>> commands;
  return commands;
}

CommandRegistrar::CommandRegistrar(const char* name, CommandSetup setup) {
  registered_commands().emplace_back(name, std::move(setup));
}

}  // namespace pilegrasp::app
