#pragma once
// Strict YAML configuration. Every error is a ConfigError whose where() is
// "FILE:LINE:COL" (1-based) or "--set ARG".
#include <pilegrasp/loader.hpp>
#include <pilegrasp/parameters.hpp>
#include <pilegrasp/planner.hpp>
#include <pilegrasp/safety.hpp>
#include <pilegrasp/types.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pilegrasp {

/// `{plugin: NAME, params: {...}}` after validation against the plugin's schema.
struct PluginSelection {
  std::string plugin;
  Parameters params;
  std::string where;  ///< location of the `plugin:` value
};

struct LoopConfig {
  int max_attempts = 40;
  double wait_for_objects_s = 2.0;   ///< bounded wait for a new frame when no object is seen
  int max_empty_frames = 3;          ///< frames with no objects before "no_objects"
  double approach_height = 0.10;     ///< m above the grasp height for the approach
  double lift_height = 0.15;         ///< m above the table after closing
  double speed = 0.25;               ///< m/s tool speed
  double acceleration = 1.0;         ///< m/s^2
  double min_index_value = 0.0;      ///< grasps below this value are not feasible
  Eigen::Vector3d bin_position{0.0, 0.0, 0.0};  ///< table frame; zero = ask the cell
  bool has_bin_position = false;
  bool use_change_detection = true;
  int failure_memory = 0;            ///< plans the retry policy remembers a failed grasp (0 = off)
  double failure_radius = 0.02;      ///< m, retry policy: "the same place"
  double failure_yaw_deg = 20.0;     ///< retry policy: "the same direction"
  bool rebound = true;               ///< planner: bound again just before each exact evaluation
};

/// The planner's options as the loop section configures them.
PlannerOptions planner_options(const LoopConfig& loop);

struct AppConfig {
  std::string path;                            ///< the top file
  std::vector<std::string> plugin_paths;       ///< absolute
  std::optional<PluginSelection> segmenter, change_detector, sampler, ranker, index;
  /// Optional coarser segmenter, planned with only when the main segmentation leaves no
  /// feasible grasp (e.g. a rigid multi-part object split into pieces that block each other).
  std::optional<PluginSelection> fallback_segmenter;
  std::vector<PluginSelection> filters;
  std::optional<GripperDescription> gripper;
  std::string gripper_file;
  LoopConfig loop;
  std::optional<PluginSelection> cell, camera, arm, gripper_device;
  SafetyEnvelope safety;
  bool has_safety = false;
  /// Named plugin maps of later sections, e.g. "quality.indices": instance -> selection.
  std::map<std::string, std::map<std::string, PluginSelection>> plugin_maps;
  /// Simple typed sections registered with register_config_section (e.g. "bench").
  std::map<std::string, Parameters> sections;
  /// Named lists of --set overrides, e.g. "bench.variants": [(name, ["a.b=1", ...])], in file order.
  std::map<std::string, std::vector<std::pair<std::string, std::vector<std::string>>>> override_maps;
};

/// A later issue's section with plain typed keys, e.g. register_config_section("bench", schema).
/// Sections with plugin maps use register_plugin_map_section("quality", "indices", kind).
void register_config_section(const std::string& name, ParamSchema schema);
void register_plugin_map_section(const std::string& section, const std::string& key, PluginKind kind);
/// A key holding a map of name -> list of "KEY.PATH=VALUE" overrides (e.g. bench variants).
void register_override_map_section(const std::string& section, const std::string& key);

struct ConfigOverride {
  std::string argument;  ///< "a.b.c=VALUE" as given
};

/// Loads, merges `extends`, applies overrides, validates against the built-in sections and
/// the plugins' schemas. Throws ConfigError.
AppConfig load_config(const std::string& path, const std::vector<std::string>& set_arguments,
                      const PluginRegistry& registry);

/// Only the `plugin_paths` of a config and its extends chain (absolute), read before the
/// plugins are scanned so that validation can see their schemas.
std::vector<std::string> read_plugin_paths(const std::string& path);

/// Gripper description file (configs/grippers/*.yaml); throws ConfigError with file:line:col.
GripperDescription load_gripper_description(const std::string& path);
ParamSchema gripper_description_schema();

}  // namespace pilegrasp
