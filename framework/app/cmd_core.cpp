// `pilegrasp plugins [--json]` and `pilegrasp validate CONFIG`.
#include "command.hpp"

#include <pilegrasp/host.hpp>

#include <nlohmann/json.hpp>

#include <iostream>

namespace pilegrasp::app {
namespace {

nlohmann::json value_json(const ParamValue& v) {
  return std::visit([](const auto& x) { return nlohmann::json(x); }, v);
}

nlohmann::json schema_json(const ParamSchema& schema) {
  nlohmann::json params = nlohmann::json::array();
  for (const auto& s : schema) {
    nlohmann::json types = nlohmann::json::array();
    for (auto t : s.types) types.push_back(to_string(t));
    params.push_back({{"name", s.name},
                      {"type", types.size() == 1 ? types[0] : types},
                      {"default", s.default_value ? value_json(*s.default_value) : nlohmann::json(nullptr)},
                      {"min", s.min ? nlohmann::json(*s.min) : nlohmann::json(nullptr)},
                      {"max", s.max ? nlohmann::json(*s.max) : nlohmann::json(nullptr)},
                      {"choices", s.choices},
                      {"unit", s.unit},
                      {"description", s.description},
                      {"required", s.required}});
  }
  return params;
}

void setup_plugins(CLI::App& root, GlobalOptions& g, std::function<void(int)> set_exit) {
  auto* cmd = root.add_subcommand("plugins", "list every discovered plugin with its parameter schema");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "machine-readable output");
  cmd->callback([&g, json, set_exit] {
    PluginRegistry registry(PluginRegistry::default_search_paths(g.plugin_paths));
    registry.scan();
    if (*json) {
      nlohmann::json out;
      out["plugins"] = nlohmann::json::array();
      for (const auto& p : registry.plugins()) {
        const auto& b = p.build_info;
        out["plugins"].push_back({{"kind", to_string(p.entry.kind)},
                                  {"name", p.entry.name},
                                  {"version", p.entry.version},
                                  {"description", p.entry.description},
                                  {"library", p.library_path},
                                  {"build_info",
                                   {{"compiler", b.compiler},
                                    {"cplusplus", b.cplusplus},
                                    {"glibcxx_use_cxx11_abi", b.cxx11_abi},
                                    {"eigen_max_align_bytes", b.eigen_max_align_bytes},
                                    {"framework_version", b.framework_version}}},
                                  {"parameters", schema_json(p.entry.schema)}});
      }
      out["rejected"] = nlohmann::json::array();
      for (const auto& r : registry.rejected()) out["rejected"].push_back({{"library", r.library_path}, {"reason", r.reason}});
      out["search_paths"] = registry.search_paths();
      std::cout << out.dump(2) << "\n";
    } else {
      for (const auto& p : registry.plugins()) {
        std::cout << to_string(p.entry.kind) << "  " << p.entry.name << " " << p.entry.version << "  (" << p.library_path << ")\n";
        if (!p.entry.description.empty()) std::cout << "    " << p.entry.description << "\n";
        for (const auto& s : p.entry.schema)
          std::cout << "    " << s.name << " : " << describe_types(s.types) << (s.unit.empty() ? "" : " [" + s.unit + "]")
                    << (s.required ? " (required)" : "") << "  " << s.description << "\n";
      }
      for (const auto& r : registry.rejected()) std::cout << "rejected " << r.library_path << ": " << r.reason << "\n";
    }
    set_exit(0);
  });
}

void setup_validate(CLI::App& root, GlobalOptions& g, std::function<void(int)> set_exit) {
  auto* cmd = root.add_subcommand("validate", "check a config against the plugins' schemas");
  auto path = std::make_shared<std::string>();
  auto sets = std::make_shared<std::vector<std::string>>();
  cmd->add_option("config", *path, "config file")->required();
  cmd->add_option("--set", *sets, "override KEY.PATH=YAML_VALUE (repeatable)");
  cmd->callback([&g, path, sets, set_exit] {
    Host host = load_host(*path, *sets, g.plugin_paths);
    std::cout << *path << ": ok\n";
    set_exit(0);
  });
}

}  // namespace

PILEGRASP_REGISTER_COMMAND(plugins, setup_plugins);
PILEGRASP_REGISTER_COMMAND(validate, setup_validate);

}  // namespace pilegrasp::app
