// Declares a plugin of a kind the host does not know.
#include <boost/dll/alias.hpp>
#include <pilegrasp/algorithms.hpp>

namespace {
class Odd final : public pilegrasp::Segmenter {
 public:
  static pilegrasp::ParamSchema schema() { return {}; }
 protected:
  void do_configure(const pilegrasp::Parameters&) override {}
  std::vector<pilegrasp::DetectedObject> do_segment(const pilegrasp::RgbdFrame&) override { return {}; }
};
pilegrasp::PluginEntry odd_entry() {
  auto e = pilegrasp::make_plugin_entry<Odd>("test_odd_kind", "1.0.0", "unknown kind");
  e.kind = static_cast<pilegrasp::PluginKind>(99);
  return e;
}
}  // namespace
PILEGRASP_PLUGIN_LIBRARY(odd_entry())
