// Template plugin: a RobustnessIndex that prefers grasps whose grasp line passes near the
// object's centroid (the distance in metres, lower is better). Copy this folder to start a
// new plugin; see docs/writing-a-plugin.md.
#include <boost/dll/alias.hpp>
#include <pilegrasp/algorithms.hpp>

#include <cmath>

namespace {

class CentroidDistanceIndex final : public pilegrasp::RobustnessIndex {
 public:
  // Declared once: the host validates YAML against it and lists it in `pilegrasp plugins`.
  static pilegrasp::ParamSchema schema() {
    return {pilegrasp::ParamBuilder("max_distance")
                .number(0.05)
                .range(0.0, 1.0)
                .unit("m")
                .doc("grasps whose line passes farther than this from the centroid are infeasible")};
  }
  [[nodiscard]] std::string unit() const override { return "m"; }
  [[nodiscard]] pilegrasp::Better better() const override { return pilegrasp::Better::Lower; }

 protected:
  void do_configure(const pilegrasp::Parameters& p) override { max_distance_ = p.get_double("max_distance"); }

  pilegrasp::IndexResult do_evaluate(const pilegrasp::GraspWrenchInput& g) override {
    // Distance from the centroid to the line through the first two contacts.
    const Eigen::Vector3d a = g.contacts[0].position, b = g.contacts[1].position;
    const Eigen::Vector3d d = b - a;
    const double len = d.norm();
    const double dist = len > 0 ? (g.centroid - a).cross(d).norm() / len : (g.centroid - a).norm();
    pilegrasp::IndexResult r;
    r.value = dist;
    r.unit = "m";
    r.better = pilegrasp::Better::Lower;
    r.feasible = dist <= max_distance_;
    r.score = -dist;  // finite, higher is better
    return r;
  }

 private:
  double max_distance_ = 0.05;
};

}  // namespace

PILEGRASP_PLUGIN_LIBRARY(pilegrasp::make_plugin_entry<CentroidDistanceIndex>(
    "template_centroid_distance", "0.1.0", "distance of the grasp line from the centroid (template plugin)"))
