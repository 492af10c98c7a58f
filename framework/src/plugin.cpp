#include <pilegrasp/plugin.hpp>

#include <spdlog/spdlog.h>

#include <stdexcept>

namespace pilegrasp {

namespace {
constexpr std::pair<PluginKind, const char*> kKindNames[] = {
    {PluginKind::Cell, "Cell"},
    {PluginKind::Camera, "Camera"},
    {PluginKind::Arm, "Arm"},
    {PluginKind::Gripper, "Gripper"},
    {PluginKind::Segmenter, "Segmenter"},
    {PluginKind::ChangeDetector, "ChangeDetector"},
    {PluginKind::GraspSampler, "GraspSampler"},
    {PluginKind::GraspFilter, "GraspFilter"},
    {PluginKind::ObjectRanker, "ObjectRanker"},
    {PluginKind::RobustnessIndex, "RobustnessIndex"},
};
}  // namespace

const char* to_string(PluginKind k) {
  for (const auto& [kind, name] : kKindNames)
    if (kind == k) return name;
  return "?";
}

PluginKind plugin_kind_from_string(const std::string& s) {
  for (const auto& [kind, name] : kKindNames)
    if (s == name) return kind;
  throw std::invalid_argument("unknown plugin kind '" + s + "'");
}

std::string to_string(const BuildInfo& b) {
  return "compiler=" + b.compiler + " __cplusplus=" + std::to_string(b.cplusplus) +
         " _GLIBCXX_USE_CXX11_ABI=" + std::to_string(b.cxx11_abi) +
         " EIGEN_MAX_ALIGN_BYTES=" + std::to_string(b.eigen_max_align_bytes) +
         " framework=" + b.framework_version;
}

BuildInfo framework_build_info() { return PILEGRASP_BUILD_INFO(); }

PluginBase::~PluginBase() = default;

void PluginBase::configure(const Parameters& params, const PluginContext& context) {
  context_ = context;
  CallTimer timer(*this);
  do_configure(params);
  spdlog::debug("{}: configured", context_.instance_name);
}

}  // namespace pilegrasp
