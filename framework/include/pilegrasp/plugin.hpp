#pragma once
// The plugin ABI. A plugin library exports one extern "C" Boost.DLL alias,
// `pilegrasp_plugin_manifest`, returning its build info and one entry per factory.
// The host refuses a library whose build info differs from its own (docs/architecture.md).
#include <pilegrasp/parameters.hpp>
#include <pilegrasp/status.hpp>
#include <pilegrasp/version.hpp>

#include <Eigen/Core>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pilegrasp {

enum class PluginKind {
  Cell, Camera, Arm, Gripper,
  Segmenter, ChangeDetector, GraspSampler, GraspFilter, ObjectRanker, RobustnessIndex,
};
const char* to_string(PluginKind k);
/// Throws std::invalid_argument for an unknown word.
PluginKind plugin_kind_from_string(const std::string& s);

/// What must match between the host and a plugin for objects to cross the boundary safely.
struct BuildInfo {
  std::string compiler;
  long cplusplus = 0;
  int cxx11_abi = 0;
  int eigen_max_align_bytes = 0;
  std::string framework_version;
  bool operator==(const BuildInfo&) const = default;
};
std::string to_string(const BuildInfo& b);

// Expanded in the translation unit that uses it, so each binary reports its own flags.
#define PILEGRASP_BUILD_INFO()                                                         \
  ::pilegrasp::BuildInfo {                                                             \
    "gcc " __VERSION__, static_cast<long>(__cplusplus), _GLIBCXX_USE_CXX11_ABI,        \
        EIGEN_MAX_ALIGN_BYTES, PILEGRASP_VERSION_STRING                                \
  }

/// The host's own build info (compiled into the framework library).
BuildInfo framework_build_info();

class Cell;
struct GripperDescription;

/// Everything a plugin receives besides its parameters. Pointers are non-owning and outlive
/// the plugin (the host destroys plugins before the cell).
struct PluginContext {
  std::string instance_name;          ///< e.g. "pipeline.segmenter"
  Cell* cell = nullptr;               ///< devices only
  const GripperDescription* gripper = nullptr;
  std::uint64_t seed = 0;             ///< for seeded randomness
};

/// Base of every plugin object. Not copyable or movable: the host owns it through a handle.
class PluginBase {
 public:
  PluginBase() = default;
  PluginBase(const PluginBase&) = delete;
  PluginBase& operator=(const PluginBase&) = delete;
  virtual ~PluginBase();

  /// Validated parameters in; throws ConfigError (bad combination) or std::exception.
  void configure(const Parameters& params, const PluginContext& context);
  [[nodiscard]] const std::string& instance_name() const { return context_.instance_name; }
  [[nodiscard]] const PluginContext& context() const { return context_; }
  /// Duration of the last work-method call (set by the non-virtual wrappers; of one of them when
  /// calls overlap, as GraspSampler::sample's may).
  [[nodiscard]] double last_call_ms() const { return last_call_ms_.load(std::memory_order_relaxed); }

 protected:
  virtual void do_configure(const Parameters& params) = 0;
  class CallTimer {
   public:
    explicit CallTimer(const PluginBase& p) : p_(p), t0_(std::chrono::steady_clock::now()) {}
    ~CallTimer() {
      p_.last_call_ms_.store(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count(),
                             std::memory_order_relaxed);
    }
   private:
    const PluginBase& p_;
    std::chrono::steady_clock::time_point t0_;
  };

 private:
  PluginContext context_;
  mutable std::atomic<double> last_call_ms_{0.0};
};

using PluginFactory = std::unique_ptr<PluginBase> (*)();

struct PluginEntry {
  PluginKind kind;
  std::string name;
  std::string version;
  std::string description;
  ParamSchema schema;
  PluginFactory create;
};

struct PluginManifest {
  BuildInfo build_info;
  std::vector<PluginEntry> entries;
};

/// Entry for a class T deriving from one interface; T provides `static ParamSchema schema()`.
template <class T>
PluginEntry make_plugin_entry(std::string name, std::string version, std::string description) {
  return PluginEntry{T::kKind, std::move(name), std::move(version), std::move(description), T::schema(),
                     []() -> std::unique_ptr<PluginBase> { return std::make_unique<T>(); }};
}

}  // namespace pilegrasp

/// Defines the library's manifest from a braced list of PluginEntry values and exports the
/// alias. Use once per plugin library, at global scope, after including <boost/dll/alias.hpp>.
/// Build info as a plain C string "compiler|__cplusplus|abi|eigen_align|version", so the host
/// can check it before touching any C++ object of the library.
#define PILEGRASP_PLUGIN_BUILD_INFO_FUNCTION(fn_name)                                         \
  inline const char* fn_name() {                                                             \
    static char buf[256];                                                                    \
    static const bool filled = [] {                                                          \
      std::snprintf(buf, sizeof buf, "%s|%ld|%d|%d|%s", "gcc " __VERSION__,                  \
                    static_cast<long>(__cplusplus), static_cast<int>(_GLIBCXX_USE_CXX11_ABI), \
                    static_cast<int>(EIGEN_MAX_ALIGN_BYTES), PILEGRASP_VERSION_STRING);      \
      return true;                                                                           \
    }();                                                                                     \
    (void)filled;                                                                            \
    return buf;                                                                              \
  }

#define PILEGRASP_PLUGIN_LIBRARY(...)                                                        \
  namespace pilegrasp_plugin_export {                                                        \
  inline const ::pilegrasp::PluginManifest* manifest() {                                     \
    static const ::pilegrasp::PluginManifest m{PILEGRASP_BUILD_INFO(), {__VA_ARGS__}};       \
    return &m;                                                                               \
  }                                                                                          \
  PILEGRASP_PLUGIN_BUILD_INFO_FUNCTION(build_info)                                           \
  }                                                                                          \
  BOOST_DLL_ALIAS(pilegrasp_plugin_export::manifest, pilegrasp_plugin_manifest)              \
  BOOST_DLL_ALIAS(pilegrasp_plugin_export::build_info, pilegrasp_plugin_build_info)
