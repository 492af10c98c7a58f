#include <pilegrasp/host.hpp>

#include <boost/filesystem.hpp>

namespace pilegrasp {

Host load_host(const std::string& config_path, const std::vector<std::string>& set_arguments,
               const std::vector<std::string>& extra_plugin_paths) {
  std::vector<std::string> paths = extra_plugin_paths;
  for (auto& p : read_plugin_paths(config_path)) paths.push_back(p);
  Host host;
  host.registry = std::make_unique<PluginRegistry>(PluginRegistry::default_search_paths(paths));
  host.registry->scan();
  host.config = load_config(config_path, set_arguments, *host.registry);
  return host;
}

namespace {
PluginContext context_for(const Host& host, const std::string& name, std::uint64_t seed, Cell* cell = nullptr) {
  PluginContext c;
  c.instance_name = name;
  c.seed = seed;
  c.cell = cell;
  c.gripper = host.config.gripper ? &*host.config.gripper : nullptr;
  return c;
}
const PluginSelection& required(const std::optional<PluginSelection>& s, const Host& host, const std::string& what) {
  if (!s) throw ConfigError(host.config.path, what + " is required by this command but the config has none");
  return *s;
}
}  // namespace

namespace {
Pipeline build_steps(const Host& host, const PluginSelection& segmenter, const std::string& segmenter_key, std::uint64_t seed) {
  const AppConfig& c = host.config;
  Pipeline p;
  p.segmenter = create_selected<Segmenter>(host, segmenter, context_for(host, segmenter_key, seed));
  if (c.change_detector && c.loop.use_change_detection)
    p.change_detector = create_selected<ChangeDetector>(host, *c.change_detector, context_for(host, "pipeline.change_detector", seed));
  p.sampler = create_selected<GraspSampler>(host, required(c.sampler, host, "pipeline.sampler"),
                                            context_for(host, "pipeline.sampler", seed));
  for (std::size_t i = 0; i < c.filters.size(); ++i)
    p.filters.push_back(create_selected<GraspFilter>(host, c.filters[i], context_for(host, "pipeline.filters." + std::to_string(i), seed)));
  if (c.ranker) p.ranker = create_selected<ObjectRanker>(host, *c.ranker, context_for(host, "pipeline.ranker", seed));
  p.index = create_selected<RobustnessIndex>(host, required(c.index, host, "pipeline.index"), context_for(host, "pipeline.index", seed));
  p.index_name = c.index->plugin;
  return p;
}
}  // namespace

Pipeline build_pipeline(const Host& host, std::uint64_t seed) {
  const AppConfig& c = host.config;
  Pipeline p = build_steps(host, required(c.segmenter, host, "pipeline.segmenter"), "pipeline.segmenter", seed);
  // The fallback gets its own instance of every step: plugins may keep per-frame state.
  if (c.fallback_segmenter)
    p.fallback = std::make_shared<Pipeline>(build_steps(host, *c.fallback_segmenter, "pipeline.fallback_segmenter", seed));
  return p;
}

Devices build_devices(const Host& host, std::uint64_t seed, std::unique_ptr<Camera> camera) {
  const AppConfig& c = host.config;
  Devices d;
  d.cell = create_selected<Cell>(host, required(c.cell, host, "devices.cell"), context_for(host, "devices.cell", seed));
  if (camera) {
    camera->configure(Parameters{}, context_for(host, "devices.camera", seed, d.cell.get()));
    d.camera = PluginHandle<Camera>(nullptr, std::move(camera), "host");  // no library to keep loaded
  } else {
    d.camera = create_selected<Camera>(host, required(c.camera, host, "devices.camera"), context_for(host, "devices.camera", seed, d.cell.get()));
  }
  d.arm = create_selected<Arm>(host, required(c.arm, host, "devices.arm"), context_for(host, "devices.arm", seed, d.cell.get()));
  d.arm->set_safety_envelope(c.safety);
  d.gripper = create_selected<Gripper>(host, required(c.gripper_device, host, "devices.gripper"),
                                       context_for(host, "devices.gripper", seed, d.cell.get()));
  return d;
}

}  // namespace pilegrasp
