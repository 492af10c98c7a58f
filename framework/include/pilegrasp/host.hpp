#pragma once
// Host-side assembly: config + registry -> pipeline and devices. Used by every subcommand.
#include <pilegrasp/config.hpp>
#include <pilegrasp/loader.hpp>
#include <pilegrasp/pick_loop.hpp>
#include <pilegrasp/planner.hpp>

#include <memory>
#include <string>
#include <vector>

namespace pilegrasp {

struct Host {
  std::unique_ptr<PluginRegistry> registry;
  AppConfig config;
};

/// Reads `plugin_paths` from the config (and its `extends` chain), scans plugins, then loads
/// and validates the whole config. Throws ConfigError / PluginLoadError.
Host load_host(const std::string& config_path, const std::vector<std::string>& set_arguments,
               const std::vector<std::string>& extra_plugin_paths = {});

/// Creates one configured plugin from a selection.
template <class T>
PluginHandle<T> create_selected(const Host& host, const PluginSelection& sel, PluginContext ctx) {
  return host.registry->create<T>(sel.plugin, sel.params, ctx);
}

/// The pipeline section (segmenter, sampler, index are required; others optional).
Pipeline build_pipeline(const Host& host, std::uint64_t seed);
/// The devices section; the cell is created first and handed to the others. A non-null
/// `camera` (a host-side source such as recorded frames) replaces the configured camera, which
/// is then never created; it is configured with the same context.
Devices build_devices(const Host& host, std::uint64_t seed, std::unique_ptr<Camera> camera = nullptr);

}  // namespace pilegrasp
