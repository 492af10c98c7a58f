#pragma once
// Plugin discovery and creation. Search order: config `plugin_paths`, PILEGRASP_PLUGIN_PATH
// (colon-separated), the build tree's plugin folder, the install prefix's plugin folder.
#include <pilegrasp/plugin.hpp>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pilegrasp {

/// Owns a plugin object and keeps its library loaded for as long as the object lives.
template <class T>
class PluginHandle {
 public:
  PluginHandle() = default;
  PluginHandle(std::shared_ptr<const void> library, std::unique_ptr<T> object, std::string plugin_name)
      : library_(std::move(library)), object_(std::move(object)), plugin_name_(std::move(plugin_name)) {}
  PluginHandle(PluginHandle&&) noexcept = default;
  PluginHandle& operator=(PluginHandle&& other) noexcept {
    object_.reset();  // destroy our object while its library is still loaded
    library_ = std::move(other.library_);
    object_ = std::move(other.object_);
    plugin_name_ = std::move(other.plugin_name_);
    return *this;
  }
  ~PluginHandle() { object_.reset(); }  // object first, then (members) the library
  T* get() const { return object_.get(); }
  T* operator->() const { return object_.get(); }
  T& operator*() const { return *object_; }
  explicit operator bool() const { return static_cast<bool>(object_); }
  [[nodiscard]] const std::string& plugin_name() const { return plugin_name_; }
  /// Number of owners of the library (for tests of the lifetime rule).
  [[nodiscard]] long library_use_count() const { return library_.use_count(); }

 private:
  std::shared_ptr<const void> library_;  // declared first: destroyed last
  std::unique_ptr<T> object_;
  std::string plugin_name_;
};

struct DiscoveredPlugin {
  PluginEntry entry;
  std::string library_path;
  BuildInfo build_info;
  std::shared_ptr<const void> library;  ///< keeps the library open
};

struct RejectedLibrary {
  std::string library_path;
  std::string reason;
};

class PluginRegistry {
 public:
  /// Paths are searched in order; missing folders are recorded (listed on a failed lookup).
  explicit PluginRegistry(std::vector<std::string> search_paths);
  /// Config paths first, then PILEGRASP_PLUGIN_PATH, the build tree and the install prefix.
  static std::vector<std::string> default_search_paths(const std::vector<std::string>& config_paths = {});

  /// Opens every *.so on the paths. Throws PluginLoadError when two plugins of one kind share
  /// a name (naming both files). Libraries that are not acceptable are kept in rejected().
  void scan();

  [[nodiscard]] const std::vector<DiscoveredPlugin>& plugins() const { return plugins_; }
  [[nodiscard]] const std::vector<RejectedLibrary>& rejected() const { return rejected_; }
  [[nodiscard]] const std::vector<std::string>& search_paths() const { return paths_; }

  /// Throws PluginLoadError listing every path tried (and rejected libraries) when absent,
  /// or naming the kind it has when the name exists with another kind.
  [[nodiscard]] const DiscoveredPlugin& find(PluginKind kind, const std::string& name) const;
  /// Schema lookup for config validation; nullptr if unknown.
  [[nodiscard]] const DiscoveredPlugin* find_any(const std::string& name) const;
  [[nodiscard]] std::vector<std::string> names_of_kind(PluginKind kind) const;

  /// Creates and configures a plugin. `params` must already be validated.
  template <class T>
  PluginHandle<T> create(const std::string& name, const Parameters& params, const PluginContext& context) const {
    const DiscoveredPlugin& p = find(T::kKind, name);
    std::unique_ptr<PluginBase> base = instantiate(p);
    T* typed = dynamic_cast<T*>(base.get());
    if (!typed) throw PluginLoadError(p.library_path + ": plugin '" + name + "' does not implement " + to_string(T::kKind));
    base.release();
    PluginHandle<T> handle(p.library, std::unique_ptr<T>(typed), name);
    configure_or_throw(*handle, p, params, context);
    return handle;
  }

 private:
  std::unique_ptr<PluginBase> instantiate(const DiscoveredPlugin& p) const;
  static void configure_or_throw(PluginBase& obj, const DiscoveredPlugin& p, const Parameters& params,
                                 const PluginContext& context);
  void open_library(const std::string& path);
  std::vector<std::string> paths_;
  std::vector<std::string> missing_paths_;
  std::vector<DiscoveredPlugin> plugins_;
  std::vector<RejectedLibrary> rejected_;
};

}  // namespace pilegrasp
