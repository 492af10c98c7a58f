// Pretends to be built by another compiler: the host must refuse it before touching its manifest.
#include <boost/dll/alias.hpp>
#include <pilegrasp/plugin.hpp>

namespace wrong {
const char* build_info() { return "gcc 4.8.5|201103|0|16|0.0.1"; }
const pilegrasp::PluginManifest* manifest() { return nullptr; }
}  // namespace wrong
BOOST_DLL_ALIAS(wrong::build_info, pilegrasp_plugin_build_info)
BOOST_DLL_ALIAS(wrong::manifest, pilegrasp_plugin_manifest)
