// `pilegrasp quality --config C --grasps G.json [--json] [--set ...] [--keep-going]` (issue 3):
// evaluates the robustness indices listed under `quality.indices` on a file of grasps.
#include "command.hpp"

#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/host.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace pilegrasp::app {
namespace {

// Registers the section even if the framework's built-in list changes (idempotent).
const bool kSectionRegistered = [] {
  register_plugin_map_section("quality", "indices", PluginKind::RobustnessIndex);
  return true;
}();

struct GraspError {
  std::string id, field, message;
};

struct ParsedGrasp {
  std::string id;
  GraspWrenchInput input;
  std::optional<GraspError> error;
};

Eigen::Vector3d read_vec3(const nlohmann::json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 3) throw GraspError{"", field, "expected an array of 3 numbers"};
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) {
    if (!j[static_cast<std::size_t>(k)].is_number()) throw GraspError{"", field, "expected an array of 3 numbers"};
    v[k] = j[static_cast<std::size_t>(k)].get<double>();
    if (!std::isfinite(v[k])) throw GraspError{"", field, "not finite"};
  }
  return v;
}

ParsedGrasp parse_grasp(const nlohmann::json& j, std::size_t index) {
  ParsedGrasp g;
  g.id = "grasps[" + std::to_string(index) + "]";
  try {
    if (!j.is_object()) throw GraspError{"", "grasp", "expected an object"};
    if (!j.contains("id")) throw GraspError{"", "id", "missing"};
    if (j["id"].is_string()) g.id = j["id"].get<std::string>();
    else if (j["id"].is_number_integer()) g.id = std::to_string(j["id"].get<long long>());
    else throw GraspError{"", "id", "expected a string"};
    if (!j.contains("centroid")) throw GraspError{"", "centroid", "missing"};
    g.input.centroid = read_vec3(j["centroid"], "centroid");
    if (!j.contains("mass")) throw GraspError{"", "mass", "missing"};
    if (!j["mass"].is_number()) throw GraspError{"", "mass", "expected a number (kg)"};
    g.input.mass_kg = j["mass"].get<double>();
    if (!std::isfinite(g.input.mass_kg) || g.input.mass_kg < 0) throw GraspError{"", "mass", "must be finite and >= 0"};
    if (!j.contains("contacts")) throw GraspError{"", "contacts", "missing"};
    if (!j["contacts"].is_array()) throw GraspError{"", "contacts", "expected an array"};
    for (std::size_t i = 0; i < j["contacts"].size(); ++i) {
      const auto& c = j["contacts"][i];
      const std::string f = "contacts[" + std::to_string(i) + "]";
      if (!c.is_object()) throw GraspError{"", f, "expected an object"};
      if (!c.contains("position")) throw GraspError{"", f + ".position", "missing"};
      if (!c.contains("normal")) throw GraspError{"", f + ".normal", "missing"};
      Contact ct;
      ct.position = read_vec3(c["position"], f + ".position");
      ct.normal = read_vec3(c["normal"], f + ".normal");
      if (ct.normal.norm() < 1e-9) throw GraspError{"", f + ".normal", "zero length, cannot be normalised"};
      ct.normal.normalize();
      g.input.contacts.push_back(ct);
    }
    const std::string problem = check_wrench_input(g.input);
    if (!problem.empty()) {
      const auto colon = problem.find(": ");
      throw GraspError{"", problem.substr(0, colon), colon == std::string::npos ? problem : problem.substr(colon + 2)};
    }
  } catch (GraspError& e) {
    e.id = g.id;
    g.error = e;
  }
  return g;
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

void setup_quality(CLI::App& root, GlobalOptions& globals, std::function<void(int)> set_exit) {
  auto* cmd = root.add_subcommand("quality", "evaluate the robustness indices of quality.indices on a grasp file");
  struct Options {
    std::string config, grasps;
    std::vector<std::string> sets;
    bool json = false, keep_going = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--config", o->config, "config file with a quality.indices section")->required();
  cmd->add_option("--grasps", o->grasps, "grasp file: {\"grasps\": [{id, centroid, mass, contacts}]}")->required();
  cmd->add_option("--set", o->sets, "override KEY.PATH=YAML_VALUE (repeatable)");
  cmd->add_flag("--json", o->json, "machine-readable output");
  cmd->add_flag("--keep-going", o->keep_going, "evaluate the valid grasps even if some are invalid");
  cmd->callback([&globals, o, set_exit] {
    Host host = load_host(o->config, o->sets, globals.plugin_paths);
    const auto section = host.config.plugin_maps.find("quality.indices");
    if (section == host.config.plugin_maps.end() || section->second.empty())
      throw ConfigError(o->config, "quality.indices: no indices configured");

    std::ifstream in(o->grasps);
    if (!in) throw InputError(o->grasps + ": cannot open");
    nlohmann::json doc;
    try {
      doc = nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
      throw InputError(o->grasps + ": invalid JSON: " + e.what());
    }
    if (!doc.is_object() || !doc.contains("grasps") || !doc["grasps"].is_array())
      throw InputError(o->grasps + ": grasps: missing or not an array");

    std::vector<ParsedGrasp> grasps;
    std::vector<GraspError> errors;
    for (std::size_t i = 0; i < doc["grasps"].size(); ++i) {
      grasps.push_back(parse_grasp(doc["grasps"][i], i));
      if (grasps.back().error) errors.push_back(*grasps.back().error);
    }
    auto print_errors = [&](std::ostream& os) {
      for (const auto& e : errors) os << "error: grasp '" << e.id << "': " << e.field << ": " << e.message << "\n";
    };
    if (!errors.empty() && !o->keep_going) {
      if (o->json) {
        nlohmann::json out{{"results", nlohmann::json::array()}, {"errors", nlohmann::json::array()}};
        for (const auto& e : errors) out["errors"].push_back({{"id", e.id}, {"field", e.field}, {"message", e.message}});
        std::cout << out.dump(2) << "\n";
      }
      print_errors(std::cerr);
      set_exit(2);
      return;
    }

    std::vector<std::pair<std::string, PluginHandle<RobustnessIndex>>> indices;
    for (const auto& [name, sel] : section->second) {
      PluginContext ctx;
      ctx.instance_name = "quality.indices." + name;
      indices.emplace_back(name, create_selected<RobustnessIndex>(host, sel, ctx));
    }

    nlohmann::json results = nlohmann::json::array();
    std::vector<std::vector<IndexResult>> table;
    std::vector<std::string> table_ids;
    for (const ParsedGrasp& g : grasps) {
      if (g.error) continue;
      nlohmann::json row{{"id", g.id}, {"indices", nlohmann::json::object()}, {"time_us", nlohmann::json::object()}};
      std::vector<IndexResult> values;
      bool failed = false;
      for (auto& [name, index] : indices) {
        try {
          const IndexResult r = index->evaluate(g.input);
          row["indices"][name] = {{"value", number_or_null(r.value)},
                                  {"unit", r.unit},
                                  {"better", r.better == Better::Higher ? "higher" : "lower"},
                                  {"feasible", r.feasible},
                                  {"score", r.score},
                                  {"case", r.case_name.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.case_name)}};
          row["time_us"][name] = index->last_call_ms() * 1000.0;
          values.push_back(r);
        } catch (const InputError& e) {
          errors.push_back({g.id, name, e.what()});
          failed = true;
          break;
        }
      }
      if (failed) continue;
      results.push_back(row);
      table.push_back(values);
      table_ids.push_back(g.id);
    }

    if (o->json) {
      nlohmann::json out{{"results", results}, {"errors", nlohmann::json::array()}};
      for (const auto& e : errors) out["errors"].push_back({{"id", e.id}, {"field", e.field}, {"message", e.message}});
      std::cout << out.dump(2) << "\n";
    } else {
      std::ostringstream os;
      os << std::left << std::setw(16) << "grasp";
      for (const auto& [name, index] : indices) os << std::setw(34) << (name + " [" + index->unit() + "]");
      os << "\n";
      for (std::size_t r = 0; r < table.size(); ++r) {
        os << std::left << std::setw(16) << table_ids[r];
        for (const IndexResult& v : table[r]) {
          std::ostringstream cell;
          if (std::isfinite(v.value)) cell << std::setprecision(8) << v.value;
          else cell << "null";
          if (!v.case_name.empty()) cell << " (" << v.case_name << ")";
          os << std::setw(34) << cell.str();
        }
        os << "\n";
      }
      std::cout << os.str();
    }
    print_errors(std::cerr);
    set_exit(errors.empty() ? 0 : 2);
  });
}

}  // namespace

PILEGRASP_REGISTER_COMMAND(quality, setup_quality);

}  // namespace pilegrasp::app
