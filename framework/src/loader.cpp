#include <pilegrasp/loader.hpp>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <boost/filesystem.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

namespace pilegrasp {

namespace fs = boost::filesystem;
namespace dll = boost::dll;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) { out.push_back(cur); cur.clear(); }
    else cur += c;
  }
  out.push_back(cur);
  return out;
}

BuildInfo parse_build_info(const std::string& s) {
  auto f = split(s, '|');
  if (f.size() != 5) throw std::runtime_error("malformed build info string '" + s + "'");
  BuildInfo b;
  b.compiler = f[0];
  b.cplusplus = std::stol(f[1]);
  b.cxx11_abi = std::stoi(f[2]);
  b.eigen_max_align_bytes = std::stoi(f[3]);
  b.framework_version = f[4];
  return b;
}

std::string describe_mismatch(const BuildInfo& host, const BuildInfo& plugin) {
  std::ostringstream o;
  auto field = [&](const char* name, const std::string& h, const std::string& p) {
    if (h != p) o << (o.tellp() > 0 ? "; " : "") << name << " is " << p << " (host: " << h << ")";
  };
  field("compiler", host.compiler, plugin.compiler);
  field("__cplusplus", std::to_string(host.cplusplus), std::to_string(plugin.cplusplus));
  field("_GLIBCXX_USE_CXX11_ABI", std::to_string(host.cxx11_abi), std::to_string(plugin.cxx11_abi));
  field("EIGEN_MAX_ALIGN_BYTES", std::to_string(host.eigen_max_align_bytes), std::to_string(plugin.eigen_max_align_bytes));
  field("framework version", host.framework_version, plugin.framework_version);
  return o.str();
}

bool is_known_kind(PluginKind k) {
  const int v = static_cast<int>(k);
  return v >= static_cast<int>(PluginKind::Cell) && v <= static_cast<int>(PluginKind::RobustnessIndex);
}

}  // namespace

PluginRegistry::PluginRegistry(std::vector<std::string> search_paths) : paths_(std::move(search_paths)) {}

std::vector<std::string> PluginRegistry::default_search_paths(const std::vector<std::string>& config_paths) {
  std::vector<std::string> out(config_paths.begin(), config_paths.end());
  if (const char* env = std::getenv("PILEGRASP_PLUGIN_PATH")) {
    for (auto& p : split(env, ':'))
      if (!p.empty()) out.push_back(p);
  }
  // The framework library knows where it lives: a build-tree framework searches the build
  // tree's plugins, an installed one the install prefix's, so the two never collide.
  boost::system::error_code ec;
  const fs::path self = dll::this_line_location(ec);
  const fs::path build_dir = PILEGRASP_BUILD_PLUGIN_DIR;
  const fs::path build_root = build_dir.parent_path();
  bool in_build_tree = false;
  if (!ec) {
    const std::string s = fs::weakly_canonical(self, ec).string();
    const std::string r = fs::weakly_canonical(build_root, ec).string();
    in_build_tree = !r.empty() && s.rfind(r, 0) == 0;
  }
  if (in_build_tree) out.push_back(build_dir.string());
  else {
    // Installed: plugins sit in <libdir>/pilegrasp/plugins next to the framework library.
    if (!ec && !self.empty()) out.push_back((self.parent_path() / "pilegrasp" / "plugins").string());
    out.push_back(PILEGRASP_INSTALL_PLUGIN_DIR);
  }
  // Remove repeated entries, keeping the first occurrence.
  std::vector<std::string> unique;
  for (auto& p : out)
    if (std::find(unique.begin(), unique.end(), p) == unique.end()) unique.push_back(p);
  return unique;
}

void PluginRegistry::scan() {
  plugins_.clear();
  rejected_.clear();
  missing_paths_.clear();
  std::vector<std::string> seen_files;
  for (const auto& dir : paths_) {
    boost::system::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      if (fs::is_regular_file(dir, ec)) {  // a path may name one library directly
        open_library(dir);
        continue;
      }
      missing_paths_.push_back(dir);
      continue;
    }
    std::vector<fs::path> files;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
      if (it->path().extension() == ".so" && fs::is_regular_file(it->path())) files.push_back(it->path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      const std::string canon = fs::weakly_canonical(f, ec).string();
      if (std::find(seen_files.begin(), seen_files.end(), canon) != seen_files.end()) continue;
      seen_files.push_back(canon);
      open_library(f.string());
    }
  }
}

void PluginRegistry::open_library(const std::string& path) {
  auto lib = std::make_shared<dll::shared_library>();
  try {
    lib->load(path, dll::load_mode::rtld_now | dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    rejected_.push_back({path, std::string("cannot be opened: ") + e.what()});
    return;
  }
  if (!lib->has("pilegrasp_plugin_build_info") || !lib->has("pilegrasp_plugin_manifest")) {
    rejected_.push_back({path, "no pilegrasp_plugin_manifest/pilegrasp_plugin_build_info symbol (not built with PILEGRASP_PLUGIN_LIBRARY)"});
    return;
  }
  BuildInfo plugin_info;
  try {
    auto& info_fn = lib->get_alias<const char*()>("pilegrasp_plugin_build_info");
    plugin_info = parse_build_info(info_fn());
  } catch (const std::exception& e) {
    rejected_.push_back({path, std::string("unreadable build info: ") + e.what()});
    return;
  }
  const BuildInfo host = framework_build_info();
  if (!(plugin_info == host)) {
    rejected_.push_back({path, "build info mismatch: " + describe_mismatch(host, plugin_info)});
    return;
  }
  const PluginManifest* manifest = nullptr;
  try {
    auto& manifest_fn = lib->get_alias<const PluginManifest*()>("pilegrasp_plugin_manifest");
    manifest = manifest_fn();
  } catch (const std::exception& e) {
    rejected_.push_back({path, std::string("manifest failed: ") + e.what()});
    return;
  }
  std::shared_ptr<const void> keep_alive = lib;
  for (const auto& entry : manifest->entries) {
    if (!is_known_kind(entry.kind)) {
      rejected_.push_back({path, "plugin '" + entry.name + "' declares an unknown kind " + std::to_string(static_cast<int>(entry.kind))});
      continue;
    }
    if (!entry.create) {
      rejected_.push_back({path, "plugin '" + entry.name + "' has no factory"});
      continue;
    }
    for (const auto& existing : plugins_) {
      if (existing.entry.name == entry.name)
        throw PluginLoadError("two plugins are named '" + entry.name + "': " + existing.library_path + " and " + path);
    }
    plugins_.push_back(DiscoveredPlugin{entry, path, plugin_info, keep_alive});
    spdlog::debug("plugin {} ({}) from {}", entry.name, to_string(entry.kind), path);
  }
}

const DiscoveredPlugin* PluginRegistry::find_any(const std::string& name) const {
  for (const auto& p : plugins_)
    if (p.entry.name == name) return &p;
  return nullptr;
}

std::vector<std::string> PluginRegistry::names_of_kind(PluginKind kind) const {
  std::vector<std::string> out;
  for (const auto& p : plugins_)
    if (p.entry.kind == kind) out.push_back(p.entry.name);
  return out;
}

const DiscoveredPlugin& PluginRegistry::find(PluginKind kind, const std::string& name) const {
  const DiscoveredPlugin* p = find_any(name);
  if (p && p->entry.kind == kind) return *p;
  if (p)
    throw PluginLoadError(p->library_path + ": plugin '" + name + "' is a " + to_string(p->entry.kind) + ", not a " +
                          to_string(kind));
  std::ostringstream o;
  o << "no " << to_string(kind) << " plugin named '" << name << "'";
  auto known = names_of_kind(kind);
  if (!known.empty()) {
    o << " (known: ";
    for (std::size_t i = 0; i < known.size(); ++i) o << (i ? ", " : "") << known[i];
    o << ")";
  }
  o << "; searched:";
  for (const auto& path : paths_) {
    o << "\n  " << path;
    if (std::find(missing_paths_.begin(), missing_paths_.end(), path) != missing_paths_.end()) o << " (missing)";
  }
  for (const auto& r : rejected_) o << "\n  rejected " << r.library_path << ": " << r.reason;
  throw PluginLoadError(o.str());
}

std::unique_ptr<PluginBase> PluginRegistry::instantiate(const DiscoveredPlugin& p) const {
  try {
    auto obj = p.entry.create();
    if (!obj) throw std::runtime_error("factory returned null");
    return obj;
  } catch (const std::exception& e) {
    throw PluginLoadError(p.library_path + ": plugin '" + p.entry.name + "' could not be created: " + e.what());
  }
}

void PluginRegistry::configure_or_throw(PluginBase& obj, const DiscoveredPlugin& p, const Parameters& params,
                                        const PluginContext& context) {
  try {
    obj.configure(params, context);
  } catch (const ConfigError& e) {
    throw ConfigError(e.where(), "plugin '" + p.entry.name + "' (" + context.instance_name + "): " +
                                     (e.where().empty() ? e.what() : std::string(e.what()).substr(e.where().size() + 2)));
  } catch (const std::exception& e) {
    throw PluginLoadError(p.library_path + ": plugin '" + p.entry.name + "' (" + context.instance_name +
                          ") failed to configure: " + e.what());
  }
}

}  // namespace pilegrasp
