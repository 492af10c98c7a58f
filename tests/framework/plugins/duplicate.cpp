// Exports a plugin name that test_plugins.so also exports (duplicate-name test).
#include <boost/dll/alias.hpp>
#include <pilegrasp/algorithms.hpp>

namespace {
class Dup final : public pilegrasp::Segmenter {
 public:
  static pilegrasp::ParamSchema schema() { return {}; }
 protected:
  void do_configure(const pilegrasp::Parameters&) override {}
  std::vector<pilegrasp::DetectedObject> do_segment(const pilegrasp::RgbdFrame&) override { return {}; }
};
}  // namespace
PILEGRASP_PLUGIN_LIBRARY(pilegrasp::make_plugin_entry<Dup>("test_segmenter", "2.0.0", "duplicate name"))
