// Strict YAML loading: extends-merging, --set overrides, validation of every key at every
// depth against built-in section schemas and the plugins' own schemas.
#include <pilegrasp/config.hpp>

#include <yaml-cpp/yaml.h>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace pilegrasp {

namespace fs = boost::filesystem;

namespace {

struct SectionSpec {
  ParamSchema schema;
  std::map<std::string, PluginKind> plugin_maps;
  std::vector<std::string> override_maps;
};

std::map<std::string, SectionSpec>& sections_registry() {
  static std::map<std::string, SectionSpec> r = [] {
    std::map<std::string, SectionSpec> m;
    m["quality"].plugin_maps["indices"] = PluginKind::RobustnessIndex;
    return m;
  }();
  return r;
}

/// Which file (or --set argument) each part of the merged tree came from, by dotted path.
class Origins {
 public:
  void set(const std::string& path, const std::string& origin) {
    // A new origin for a subtree replaces everything recorded below it.
    for (auto it = map_.begin(); it != map_.end();) {
      if (is_prefix(path, it->first)) it = map_.erase(it);
      else ++it;
    }
    map_[path] = origin;
  }
  [[nodiscard]] std::string get(const std::string& path) const {
    std::string best;
    std::size_t best_len = 0;
    bool found = false;
    for (const auto& [p, o] : map_) {
      if (is_prefix(p, path) && (!found || p.size() >= best_len)) {
        best = o;
        best_len = p.size();
        found = true;
      }
    }
    return best;
  }

 private:
  static bool is_prefix(const std::string& prefix, const std::string& path) {
    if (prefix.empty()) return true;
    if (path.size() < prefix.size() || path.compare(0, prefix.size(), prefix) != 0) return false;
    return path.size() == prefix.size() || path[prefix.size()] == '.';
  }
  std::map<std::string, std::string> map_;
};

std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

struct Doc {
  YAML::Node root;
  Origins origins;
  const PluginRegistry* registry = nullptr;

  [[nodiscard]] std::string where(const YAML::Node& node, const std::string& path) const {
    const std::string origin = origins.get(path);
    if (origin.rfind("--set ", 0) == 0) return origin;
    const YAML::Mark m = node.Mark();
    if (m.is_null()) return origin;
    return origin + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
  }
  [[noreturn]] void fail(const YAML::Node& node, const std::string& path, const std::string& message) const {
    throw ConfigError(where(node, path), message);
  }
  [[nodiscard]] std::string file_of(const std::string& path) const { return origins.get(path); }
};

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string unknown_key_message(const std::string& key, const std::string& where_in,
                                const std::vector<std::string>& allowed) {
  std::string msg = "unknown key '" + key + "'" + (where_in.empty() ? "" : " in " + where_in);
  std::string best;
  std::size_t best_d = 3;
  for (const auto& a : allowed) {
    auto d = edit_distance(key, a);
    if (d < best_d) { best_d = d; best = a; }
  }
  if (!best.empty()) msg += " (did you mean '" + best + "'?)";
  else if (!allowed.empty()) {
    msg += " (expected one of: ";
    for (std::size_t i = 0; i < allowed.size(); ++i) msg += (i ? ", " : "") + allowed[i];
    msg += ")";
  }
  return msg;
}

std::string node_kind(const YAML::Node& n) {
  if (n.IsMap()) return "a map";
  if (n.IsSequence()) return "a list";
  if (n.IsNull()) return "nothing";
  return "'" + n.Scalar() + "'";
}

void merge_into(YAML::Node base, const YAML::Node& overlay, const std::string& path, const std::string& file,
                Origins& origins) {
  for (auto it = overlay.begin(); it != overlay.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (path.empty() && key == "extends") continue;
    const std::string sub = join(path, key);
    // Const lookup: yaml-cpp's non-const operator[] leaves a pending undefined entry behind.
    const YAML::Node& const_base = base;
    YAML::Node b = const_base[key];
    if (b.IsDefined() && b.IsMap() && it->second.IsMap()) {
      merge_into(b, it->second, sub, file, origins);
    } else {
      // Re-insert with the overlay's own key node, so the key keeps its file position.
      if (b.IsDefined()) base.remove(key);
      base.force_insert(it->first, it->second);
      origins.set(sub, file);
    }
  }
}

YAML::Node load_yaml_file(const std::string& path, const std::string& where_from) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(where_from, "cannot open '" + path + "'");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1),
                      "YAML syntax error: " + e.msg);
  }
}

/// Loads a file and its extends chain; returns the merged tree, recording origins.
YAML::Node load_with_extends(const std::string& path, std::vector<std::string>& chain, Origins& origins,
                             const std::string& where_from) {
  boost::system::error_code ec;
  const std::string canon = fs::weakly_canonical(path, ec).string();
  YAML::Node doc = load_yaml_file(path, where_from);
  if (doc.IsNull()) doc = YAML::Node(YAML::NodeType::Map);
  if (!doc.IsMap()) {
    const YAML::Mark m = doc.Mark();
    throw ConfigError(path + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1),
                      "a config must be a map of sections, got " + node_kind(doc));
  }
  chain.push_back(canon);
  YAML::Node merged(YAML::NodeType::Map);
  const YAML::Node ext = doc["extends"];
  if (ext.IsDefined()) {
    const YAML::Mark m = ext.Mark();
    const std::string here = path + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
    if (!ext.IsScalar()) throw ConfigError(here, "extends: expected a file name, got " + node_kind(ext));
    fs::path base = ext.Scalar();
    if (base.is_relative()) base = fs::path(path).parent_path() / base;
    const std::string base_canon = fs::weakly_canonical(base, ec).string();
    if (std::find(chain.begin(), chain.end(), base_canon) != chain.end())
      throw ConfigError(here, "extends cycle: '" + base.string() + "' is already being loaded");
    merged = load_with_extends(base.string(), chain, origins, here);
  } else {
    origins.set("", path);
  }
  merge_into(merged, doc, "", path, origins);
  chain.pop_back();
  return merged;
}

void apply_override(Doc& doc, const std::string& arg) {
  const std::string origin = "--set " + arg;
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0) throw ConfigError(origin, "expected KEY.PATH=VALUE");
  const std::string path = arg.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(arg.substr(eq + 1));
  } catch (const YAML::ParserException& e) {
    throw ConfigError(origin, "value is not valid YAML: " + e.msg);
  }
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw ConfigError(origin, "empty component in key path '" + path + "'");
    parts.push_back(p);
  }
  // Walk with const lookups (yaml-cpp's non-const operator[] inserts pending entries).
  std::vector<YAML::Node> stack{doc.root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    const YAML::Node& cur = stack.back();
    if (cur.IsSequence()) {
      std::size_t idx = 0;
      try { idx = std::stoul(parts[i]); } catch (...) { throw ConfigError(origin, "'" + parts[i] + "' is not a list index"); }
      if (idx >= cur.size()) throw ConfigError(origin, "list index " + parts[i] + " is out of range");
      stack.push_back(cur[idx]);
      continue;
    }
    if (!cur.IsMap() && !cur.IsNull()) throw ConfigError(origin, "'" + parts[i] + "' is inside a value that is not a map");
    YAML::Node next = cur[parts[i]];
    if (!next.IsDefined()) {
      YAML::Node fresh(YAML::NodeType::Map);
      YAML::Node mutable_cur = stack.back();
      mutable_cur.force_insert(parts[i], fresh);
      stack.push_back(fresh);
    } else {
      stack.push_back(next);
    }
  }
  YAML::Node parent = stack.back();
  if (parent.IsSequence()) {
    std::size_t idx = 0;
    try { idx = std::stoul(parts.back()); } catch (...) { throw ConfigError(origin, "'" + parts.back() + "' is not a list index"); }
    if (idx >= parent.size()) throw ConfigError(origin, "list index out of range");
    parent[idx] = value;
  } else {
    const YAML::Node& const_parent = parent;
    if (const_parent[parts.back()].IsDefined()) parent.remove(parts.back());
    parent.force_insert(parts.back(), value);
  }
  std::string joined;
  for (const auto& p : parts) joined = join(joined, p);
  doc.origins.set(joined, origin);
}

// ---- typed values --------------------------------------------------------------------

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  try {
    std::size_t pos = 0;
    out = std::stod(s, &pos);
    return pos == s.size();
  } catch (...) {
    return false;
  }
}
bool parse_int(const std::string& s, std::int64_t& out) {
  if (s.empty()) return false;
  try {
    std::size_t pos = 0;
    out = std::stoll(s, &pos);
    return pos == s.size();
  } catch (...) {
    return false;
  }
}
bool accepts(const ParamSpec& spec, ParamType t) {
  return std::find(spec.types.begin(), spec.types.end(), t) != spec.types.end();
}

ParamValue convert_value(const Doc& doc, const ParamSpec& spec, const YAML::Node& node, const std::string& path) {
  const std::string expected = "expected " + describe_types(spec.types);
  if (node.IsScalar()) {
    const std::string& s = node.Scalar();
    const bool quoted = node.Tag() == "!";
    if (!quoted && accepts(spec, ParamType::Bool)) {
      if (s == "true" || s == "True" || s == "yes" || s == "on") return true;
      if (s == "false" || s == "False" || s == "no" || s == "off") return false;
    }
    std::int64_t i = 0;
    double d = 0;
    if (!quoted && accepts(spec, ParamType::Int) && parse_int(s, i)) return i;
    if (!quoted && accepts(spec, ParamType::Double) && parse_double(s, d)) {
      if (!std::isfinite(d)) doc.fail(node, path, "'" + spec.name + "' must be a finite number, got '" + s + "'");
      return d;
    }
    if (accepts(spec, ParamType::String)) return s;
    if (accepts(spec, ParamType::Int) && parse_double(s, d))
      doc.fail(node, path, "'" + spec.name + "': expected an integer, got '" + s + "'");
    doc.fail(node, path, "'" + spec.name + "': " + expected + ", got '" + s + "'");
  }
  if (node.IsSequence()) {
    if (accepts(spec, ParamType::DoubleList)) {
      std::vector<double> v;
      for (std::size_t k = 0; k < node.size(); ++k) {
        double d = 0;
        if (!node[k].IsScalar() || !parse_double(node[k].Scalar(), d) || !std::isfinite(d))
          doc.fail(node[k], path, "'" + spec.name + "' element " + std::to_string(k + 1) + ": expected a finite number, got " +
                                      node_kind(node[k]));
        v.push_back(d);
      }
      return v;
    }
    if (accepts(spec, ParamType::StringList)) {
      std::vector<std::string> v;
      for (std::size_t k = 0; k < node.size(); ++k) {
        if (!node[k].IsScalar())
          doc.fail(node[k], path, "'" + spec.name + "' element " + std::to_string(k + 1) + ": expected a string, got " + node_kind(node[k]));
        v.push_back(node[k].Scalar());
      }
      return v;
    }
  }
  doc.fail(node, path, "'" + spec.name + "': " + expected + ", got " + node_kind(node));
}

/// Validates a map of plain keys against a schema; `what` names the map in messages.
Parameters validate_params(const Doc& doc, const YAML::Node& node, const std::string& path, const ParamSchema& schema,
                           const std::string& what, const YAML::Node& owner) {
  Parameters out;
  std::vector<std::string> names;
  for (const auto& s : schema) names.push_back(s.name);
  if (node.IsDefined() && !node.IsNull()) {
    if (!node.IsMap()) doc.fail(node, path, what + ": expected a map of parameters, got " + node_kind(node));
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.Scalar();
      const std::string sub = join(path, key);
      auto spec = std::find_if(schema.begin(), schema.end(), [&](const ParamSpec& s) { return s.name == key; });
      if (spec == schema.end()) doc.fail(it->first, sub, unknown_key_message(key, what, names));
      ParamValue v = convert_value(doc, *spec, it->second, sub);
      // A union of a word and numbers: a word must be one of the choices.
      std::string problem = check_param_value(*spec, v);
      if (!problem.empty()) doc.fail(it->second, sub, problem);
      out.set(key, std::move(v));
    }
  }
  for (const auto& s : schema) {
    if (out.has(s.name)) continue;
    if (s.required) {
      const YAML::Node& at = (node.IsDefined() && !node.IsNull()) ? node : owner;
      doc.fail(at, path, what + ": missing required parameter '" + s.name + "' (" + describe_types(s.types) +
                             (s.unit.empty() ? "" : ", " + s.unit) + ")");
    }
    if (s.default_value) out.set(s.name, *s.default_value);
  }
  return out;
}

PluginSelection validate_selection(const Doc& doc, const YAML::Node& node, const std::string& path, PluginKind kind) {
  if (!node.IsMap()) doc.fail(node, path, path + ": expected {plugin: NAME, params: {...}}, got " + node_kind(node));
  YAML::Node plugin_node;
  YAML::Node params_node;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (key == "plugin") plugin_node = it->second;
    else if (key == "params") params_node = it->second;
    else doc.fail(it->first, join(path, key), unknown_key_message(key, path, {"plugin", "params"}));
  }
  if (!plugin_node.IsDefined()) doc.fail(node, path, path + ": missing required key 'plugin'");
  if (!plugin_node.IsScalar()) doc.fail(plugin_node, join(path, "plugin"), path + ".plugin: expected a plugin name, got " + node_kind(plugin_node));
  const std::string name = plugin_node.Scalar();
  const std::string plugin_path = join(path, "plugin");
  const DiscoveredPlugin* found = doc.registry->find_any(name);
  if (!found) {
    std::string msg = "unknown " + std::string(to_string(kind)) + " plugin '" + name + "'";
    auto known = doc.registry->names_of_kind(kind);
    std::string best;
    std::size_t best_d = 4;
    for (const auto& k : known) {
      auto d = edit_distance(name, k);
      if (d < best_d) { best_d = d; best = k; }
    }
    if (!best.empty()) msg += " (did you mean '" + best + "'?)";
    else if (!known.empty()) {
      msg += " (known: ";
      for (std::size_t i = 0; i < known.size(); ++i) msg += (i ? ", " : "") + known[i];
      msg += ")";
    } else {
      msg += " (no " + std::string(to_string(kind)) + " plugins found; searched";
      for (const auto& p : doc.registry->search_paths()) msg += " " + p;
      msg += ")";
    }
    doc.fail(plugin_node, plugin_path, msg);
  }
  if (found->entry.kind != kind)
    doc.fail(plugin_node, plugin_path, "plugin '" + name + "' is a " + to_string(found->entry.kind) + ", but " + path +
                                            " needs a " + to_string(kind) + " (" + found->library_path + ")");
  PluginSelection sel;
  sel.plugin = name;
  sel.where = doc.where(plugin_node, plugin_path);
  sel.params = validate_params(doc, params_node, join(path, "params"), found->entry.schema,
                               path + ".params (plugin " + name + ")", node);
  return sel;
}

ParamSchema loop_schema() {
  return {
      ParamBuilder("max_attempts").integer(40).range(1, 100000).unit("1").doc("stop after this many grasp attempts"),
      ParamBuilder("wait_for_objects_s").number(2.0).range(0, 3600).unit("s").doc("bounded wait for a new frame when no object is seen"),
      ParamBuilder("max_empty_frames").integer(3).range(1, 1000).unit("1").doc("frames without objects before stopping with no_objects"),
      ParamBuilder("approach_height").number(0.10).range(0.0, 1.0).unit("m").doc("approach this far above the grasp height"),
      ParamBuilder("lift_height").number(0.15).range(0.0, 1.0).unit("m").doc("lift to this height above the table after closing"),
      ParamBuilder("speed").number(0.25).range(0.001, 3.0).unit("m/s").doc("tool speed of the pick motions"),
      ParamBuilder("acceleration").number(1.0).range(0.001, 20.0).unit("m/s^2").doc("tool acceleration of the pick motions"),
      ParamBuilder("min_index_value").number(0.0).range(-1e9, 1e9).unit("index unit").doc("grasps whose index value is below this are not feasible"),
      ParamBuilder("bin_position").numbers({}, std::nullopt).unit("m").doc("table-frame drop point [x, y, z]; empty = the cell's bin"),
      ParamBuilder("change_detection").boolean(true).doc("reuse hypotheses of unchanged objects (needs pipeline.change_detector)"),
      ParamBuilder("failure_memory").integer(0).range(0, 1000).unit("plans").doc("retry policy: for this many plans after a failed grasp, its object is tried last and grasps like it last within the object (0 = off)"),
      ParamBuilder("failure_radius").number(0.02).range(0.0, 1.0).unit("m").doc("retry policy: a grasp centre this near a failed one is in the same place"),
      ParamBuilder("failure_yaw_deg").number(20.0).range(0.0, 90.0).unit("deg").doc("retry policy: a grasp yaw this near a failed one is the same direction"),
      ParamBuilder("rebound").boolean(true).doc("ask the index for each candidate's bound again just before its exact evaluation"),
  };
}

ParamSchema safety_schema() {
  return {
      ParamBuilder("workspace_min").numbers({-1.0, -1.0, -0.05}, 3).unit("m").doc("tool position lower corner, robot base frame"),
      ParamBuilder("workspace_max").numbers({1.0, 1.0, 1.0}, 3).unit("m").doc("tool position upper corner, robot base frame"),
      ParamBuilder("max_tool_speed").number(0.5).range(0.0, 5.0).unit("m/s").doc("largest tool speed a move may request"),
      ParamBuilder("max_tool_acceleration").number(1.5).range(0.0, 50.0).unit("m/s^2").doc("largest tool acceleration a move may request"),
      ParamBuilder("joint_min").numbers({}).unit("rad").doc("joint lower limits (empty = not checked)"),
      ParamBuilder("joint_max").numbers({}).unit("rad").doc("joint upper limits (empty = not checked)"),
  };
}

GripperDescription gripper_from_params(const Parameters& p) {
  GripperDescription g;
  g.name = p.get_string("name");
  g.max_stroke = p.get_double("max_stroke");
  g.min_stroke = p.get_double("min_stroke");
  g.finger_width = p.get_double("finger_width");
  g.finger_thickness = p.get_double("finger_thickness");
  g.finger_depth = p.get_double("finger_depth");
  g.max_grip_force = p.get_double("max_grip_force");
  g.friction_coefficient = p.get_double("friction_coefficient");
  g.moment_friction_coefficient = p.get_double("moment_friction_coefficient");
  g.approach_clearance = p.get_double("approach_clearance");
  g.opening_margin = p.get_double("opening_margin");
  const double interference = p.get_double("interference_distance");
  // Negative = the default: finger thickness + clearance.
  g.interference_distance = interference >= 0 ? interference : g.finger_thickness + g.approach_clearance;
  return g;
}

void check_gripper(const Doc& doc, const YAML::Node& node, const std::string& path, const GripperDescription& g) {
  if (g.min_stroke > g.max_stroke)
    doc.fail(node, path, "gripper: min_stroke " + std::to_string(g.min_stroke) + " m is larger than max_stroke " +
                             std::to_string(g.max_stroke) + " m");
}

GripperDescription load_gripper_file(const std::string& file, const std::string& where_from) {
  Doc doc;
  doc.root = load_yaml_file(file, where_from);
  doc.origins.set("", file);
  if (!doc.root.IsMap()) doc.fail(doc.root, "", "a gripper description must be a map, got " + node_kind(doc.root));
  Parameters p = validate_params(doc, doc.root, "", gripper_description_schema(), "gripper description", doc.root);
  GripperDescription g = gripper_from_params(p);
  check_gripper(doc, doc.root, "", g);
  return g;
}

std::vector<double> vec(const Parameters& p, const std::string& name) { return p.get_doubles(name); }

}  // namespace

ParamSchema gripper_description_schema() {
  return {
      ParamBuilder("name").word("gripper").unit("").doc("gripper model name"),
      ParamBuilder("max_stroke").number(0.085).range(0.001, 1.0).unit("m").doc("largest opening between the pads"),
      ParamBuilder("min_stroke").number(0.0).range(0.0, 1.0).unit("m").doc("smallest opening a grasp may use"),
      ParamBuilder("finger_width").number(0.022).range(0.001, 0.5).unit("m").doc("pad extent across the closing direction"),
      ParamBuilder("finger_thickness").number(0.01).range(0.001, 0.5).unit("m").doc("pad extent along the closing direction"),
      ParamBuilder("finger_depth").number(0.04).range(0.001, 0.5).unit("m").doc("pad length along the approach (vertical)"),
      ParamBuilder("max_grip_force").number(200.0).range(0.1, 1e5).unit("N").doc("largest grip force per finger"),
      ParamBuilder("friction_coefficient").number(0.6).range(0.0, 10.0).unit("1").doc("Coulomb friction of the pads"),
      ParamBuilder("moment_friction_coefficient").number(0.012).range(0.0, 1.0).unit("m").doc("soft-finger moment limit per newton of normal force"),
      ParamBuilder("approach_clearance").number(0.005).range(0.0, 0.2).unit("m").doc("pads are placed this far outside their contacts"),
      ParamBuilder("opening_margin").number(0.005).range(0.0, 0.05).unit("m").doc("the fingers open this much wider per side than the pads' planned placement; the collision filter checks that far out"),
      ParamBuilder("interference_distance").number(-1.0).range(-1.0, 1.0).unit("m").doc("paper's gripper width of the interference matrix; negative = finger_thickness + approach_clearance"),
  };
}

void register_config_section(const std::string& name, ParamSchema schema) {
  sections_registry()[name].schema = std::move(schema);
}
void register_plugin_map_section(const std::string& section, const std::string& key, PluginKind kind) {
  sections_registry()[section].plugin_maps[key] = kind;
}
void register_override_map_section(const std::string& section, const std::string& key) {
  auto& v = sections_registry()[section].override_maps;
  if (std::find(v.begin(), v.end(), key) == v.end()) v.push_back(key);
}

GripperDescription load_gripper_description(const std::string& path) { return load_gripper_file(path, ""); }

std::vector<std::string> read_plugin_paths(const std::string& path) {
  Origins origins;
  std::vector<std::string> chain;
  YAML::Node root = load_with_extends(path, chain, origins, "");
  std::vector<std::string> out;
  const YAML::Node list = root["plugin_paths"];
  if (!list.IsDefined() || !list.IsSequence()) return out;  // full validation reports it later
  for (std::size_t k = 0; k < list.size(); ++k) {
    if (!list[k].IsScalar()) continue;
    fs::path p = list[k].Scalar();
    if (p.is_relative()) p = fs::path(origins.get("plugin_paths")).parent_path() / p;
    out.push_back(fs::absolute(p).lexically_normal().string());
  }
  return out;
}

AppConfig load_config(const std::string& path, const std::vector<std::string>& set_arguments, const PluginRegistry& registry) {
  Doc doc;
  doc.registry = &registry;
  std::vector<std::string> chain;
  doc.root = load_with_extends(path, chain, doc.origins, "");
  for (const auto& arg : set_arguments) apply_override(doc, arg);

  AppConfig cfg;
  cfg.path = path;
  static const std::vector<std::string> kBuiltin = {"plugin_paths", "pipeline", "gripper", "loop", "devices", "safety"};
  std::vector<std::string> top_allowed = kBuiltin;
  for (const auto& [name, spec] : sections_registry()) top_allowed.push_back(name);

  for (auto it = doc.root.begin(); it != doc.root.end(); ++it) {
    const std::string key = it->first.Scalar();
    const YAML::Node value = it->second;
    if (key == "extends") continue;
    if (std::find(top_allowed.begin(), top_allowed.end(), key) == top_allowed.end())
      doc.fail(it->first, key, unknown_key_message(key, "the config", top_allowed));

    if (key == "plugin_paths") {
      if (!value.IsSequence()) doc.fail(value, key, "plugin_paths: expected a list of folders, got " + node_kind(value));
      for (std::size_t k = 0; k < value.size(); ++k) {
        if (!value[k].IsScalar()) doc.fail(value[k], key, "plugin_paths element: expected a folder name");
        fs::path p = value[k].Scalar();
        if (p.is_relative()) p = fs::path(doc.file_of(key)).parent_path() / p;
        cfg.plugin_paths.push_back(fs::absolute(p).lexically_normal().string());
      }
    } else if (key == "pipeline") {
      if (!value.IsMap()) doc.fail(value, key, "pipeline: expected a map, got " + node_kind(value));
      static const std::vector<std::pair<std::string, PluginKind>> steps = {
          {"segmenter", PluginKind::Segmenter}, {"fallback_segmenter", PluginKind::Segmenter},
          {"change_detector", PluginKind::ChangeDetector},
          {"sampler", PluginKind::GraspSampler}, {"filters", PluginKind::GraspFilter},
          {"ranker", PluginKind::ObjectRanker}, {"index", PluginKind::RobustnessIndex}};
      std::vector<std::string> names;
      for (const auto& s : steps) names.push_back(s.first);
      for (auto st = value.begin(); st != value.end(); ++st) {
        const std::string step = st->first.Scalar();
        const std::string sub = join(key, step);
        auto found = std::find_if(steps.begin(), steps.end(), [&](auto& s) { return s.first == step; });
        if (found == steps.end()) doc.fail(st->first, sub, unknown_key_message(step, "pipeline", names));
        if (st->second.IsNull()) continue;  // `step: null` (e.g. from --set) switches an optional step off
        if (step == "filters") {
          if (!st->second.IsSequence()) doc.fail(st->second, sub, "pipeline.filters: expected a list of {plugin, params}, got " + node_kind(st->second));
          for (std::size_t k = 0; k < st->second.size(); ++k)
            cfg.filters.push_back(validate_selection(doc, st->second[k], sub + "." + std::to_string(k), found->second));
          continue;
        }
        PluginSelection sel = validate_selection(doc, st->second, sub, found->second);
        if (step == "segmenter") cfg.segmenter = sel;
        else if (step == "fallback_segmenter") cfg.fallback_segmenter = sel;
        else if (step == "change_detector") cfg.change_detector = sel;
        else if (step == "sampler") cfg.sampler = sel;
        else if (step == "ranker") cfg.ranker = sel;
        else if (step == "index") cfg.index = sel;
      }
    } else if (key == "devices") {
      if (!value.IsMap()) doc.fail(value, key, "devices: expected a map, got " + node_kind(value));
      static const std::vector<std::pair<std::string, PluginKind>> devs = {
          {"cell", PluginKind::Cell}, {"camera", PluginKind::Camera}, {"arm", PluginKind::Arm}, {"gripper", PluginKind::Gripper}};
      std::vector<std::string> names;
      for (const auto& s : devs) names.push_back(s.first);
      for (auto d = value.begin(); d != value.end(); ++d) {
        const std::string dev = d->first.Scalar();
        const std::string sub = join(key, dev);
        auto found = std::find_if(devs.begin(), devs.end(), [&](auto& s) { return s.first == dev; });
        if (found == devs.end()) doc.fail(d->first, sub, unknown_key_message(dev, "devices", names));
        PluginSelection sel = validate_selection(doc, d->second, sub, found->second);
        if (dev == "cell") cfg.cell = sel;
        else if (dev == "camera") cfg.camera = sel;
        else if (dev == "arm") cfg.arm = sel;
        else cfg.gripper_device = sel;
      }
    } else if (key == "gripper") {
      if (value.IsScalar()) {
        fs::path p = value.Scalar();
        if (p.is_relative()) p = fs::path(doc.file_of(key)).parent_path() / p;
        cfg.gripper_file = p.lexically_normal().string();
        cfg.gripper = load_gripper_file(cfg.gripper_file, doc.where(value, key));
      } else if (value.IsMap()) {
        Parameters p = validate_params(doc, value, key, gripper_description_schema(), "gripper", value);
        cfg.gripper = gripper_from_params(p);
        check_gripper(doc, value, key, *cfg.gripper);
      } else {
        doc.fail(value, key, "gripper: expected a gripper description file name or map, got " + node_kind(value));
      }
    } else if (key == "loop") {
      Parameters p = validate_params(doc, value, key, loop_schema(), "loop", value);
      cfg.loop.max_attempts = static_cast<int>(p.get_int("max_attempts"));
      cfg.loop.wait_for_objects_s = p.get_double("wait_for_objects_s");
      cfg.loop.max_empty_frames = static_cast<int>(p.get_int("max_empty_frames"));
      cfg.loop.approach_height = p.get_double("approach_height");
      cfg.loop.lift_height = p.get_double("lift_height");
      cfg.loop.speed = p.get_double("speed");
      cfg.loop.acceleration = p.get_double("acceleration");
      cfg.loop.min_index_value = p.get_double("min_index_value");
      cfg.loop.use_change_detection = p.get_bool("change_detection");
      cfg.loop.failure_memory = static_cast<int>(p.get_int("failure_memory"));
      cfg.loop.failure_radius = p.get_double("failure_radius");
      cfg.loop.failure_yaw_deg = p.get_double("failure_yaw_deg");
      cfg.loop.rebound = p.get_bool("rebound");
      auto bin = vec(p, "bin_position");
      if (!bin.empty()) {
        if (bin.size() != 3) doc.fail(value["bin_position"], join(key, "bin_position"), "loop.bin_position: expected 3 numbers");
        cfg.loop.bin_position = Eigen::Vector3d(bin[0], bin[1], bin[2]);
        cfg.loop.has_bin_position = true;
      }
    } else if (key == "safety") {
      Parameters p = validate_params(doc, value, key, safety_schema(), "safety", value);
      auto lo = vec(p, "workspace_min"), hi = vec(p, "workspace_max");
      for (int k = 0; k < 3; ++k)
        if (lo[k] > hi[k]) doc.fail(value, key, "safety: workspace_min is above workspace_max on axis " + std::to_string(k + 1));
      cfg.safety.workspace_min = Eigen::Vector3d(lo[0], lo[1], lo[2]);
      cfg.safety.workspace_max = Eigen::Vector3d(hi[0], hi[1], hi[2]);
      cfg.safety.max_tool_speed = p.get_double("max_tool_speed");
      cfg.safety.max_tool_acceleration = p.get_double("max_tool_acceleration");
      cfg.safety.joint_min = vec(p, "joint_min");
      cfg.safety.joint_max = vec(p, "joint_max");
      cfg.has_safety = true;
    } else {
      const SectionSpec& spec = sections_registry().at(key);
      if (!value.IsMap()) doc.fail(value, key, key + ": expected a map, got " + node_kind(value));
      YAML::Node plain(YAML::NodeType::Map);
      std::vector<std::string> names;
      for (const auto& s : spec.schema) names.push_back(s.name);
      for (const auto& [k, kind] : spec.plugin_maps) names.push_back(k);
      for (const auto& k : spec.override_maps) names.push_back(k);
      for (auto e = value.begin(); e != value.end(); ++e) {
        const std::string sub_key = e->first.Scalar();
        const std::string sub = join(key, sub_key);
        if (std::find(spec.override_maps.begin(), spec.override_maps.end(), sub_key) != spec.override_maps.end()) {
          if (!e->second.IsMap()) doc.fail(e->second, sub, sub + ": expected a map of name -> list of KEY.PATH=VALUE overrides, got " + node_kind(e->second));
          auto& out = cfg.override_maps[sub];
          for (auto v = e->second.begin(); v != e->second.end(); ++v) {
            const std::string vname = v->first.Scalar();
            std::vector<std::string> overrides;
            if (!v->second.IsNull()) {
              if (!v->second.IsSequence()) doc.fail(v->second, join(sub, vname), sub + "." + vname + ": expected a list of KEY.PATH=VALUE strings, got " + node_kind(v->second));
              for (std::size_t i = 0; i < v->second.size(); ++i) {
                const YAML::Node item = v->second[i];
                if (!item.IsScalar() || item.Scalar().find('=') == std::string::npos)
                  doc.fail(item, join(sub, vname), sub + "." + vname + ": expected KEY.PATH=VALUE, got " + node_kind(item));
                overrides.push_back(item.Scalar());
              }
            }
            out.emplace_back(vname, std::move(overrides));
          }
          continue;
        }
        auto pm = spec.plugin_maps.find(sub_key);
        if (pm != spec.plugin_maps.end()) {
          if (!e->second.IsMap()) doc.fail(e->second, sub, sub + ": expected a map of name -> {plugin, params}, got " + node_kind(e->second));
          auto& out = cfg.plugin_maps[sub];
          for (auto inst = e->second.begin(); inst != e->second.end(); ++inst)
            out[inst->first.Scalar()] = validate_selection(doc, inst->second, join(sub, inst->first.Scalar()), pm->second);
          continue;
        }
        auto s = std::find_if(spec.schema.begin(), spec.schema.end(), [&](const ParamSpec& p) { return p.name == sub_key; });
        if (s == spec.schema.end()) doc.fail(e->first, sub, unknown_key_message(sub_key, key, names));
        plain[e->first] = e->second;
      }
      cfg.sections[key] = validate_params(doc, plain, key, spec.schema, key, value);
    }
  }
  for (const auto& [name, spec] : sections_registry())
    if (!cfg.sections.count(name)) cfg.sections[name] = Parameters::defaults(spec.schema);
  return cfg;
}

PlannerOptions planner_options(const LoopConfig& loop) {
  PlannerOptions o;
  o.min_index_value = loop.min_index_value;
  o.rebound = loop.rebound;
  o.failure_memory = loop.failure_memory;
  o.failure_radius = loop.failure_radius;
  o.failure_yaw_rad = loop.failure_yaw_deg * M_PI / 180.0;
  return o;
}

}  // namespace pilegrasp
