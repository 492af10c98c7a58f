// Plugin shim: four RobustnessIndex plugins over pilegrasp_quality (issue 3).
#include <boost/dll/alias.hpp>
#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/quality/quality.hpp>

#include <cmath>
#include <deque>
#include <limits>

namespace {

using namespace pilegrasp;
using quality::Method;

constexpr double kLargeScore = std::numeric_limits<double>::max();

ParamSpec p_fbar() {
  return ParamBuilder("max_grip_force").number(200).range(0, 1e5).unit("N").doc("maximum grip force per finger (fbar)");
}
ParamSpec p_mu_f() {
  return ParamBuilder("friction_coefficient").number(0.6).range(0, 10).unit("1").doc("Coulomb friction coefficient mu_f");
}
ParamSpec p_mu_n() {
  return ParamBuilder("moment_friction_coefficient").number(0.012).range(0, 10).unit("m")
      .doc("soft-finger moment coefficient mu_n: |n_i| <= mu_n * normal force (spec §3.3: 0.012, paper prints 0.12)");
}
ParamSpec p_center() {
  return ParamBuilder("wrench_box_center").numbers({0, 0, 0, 0, 0, 0}, 6).or_type(ParamType::String).choices({"weight"})
      .unit("N,N,N,N*m,N*m,N*m").doc("centre of the task wrench box E, or 'weight' for (0,0,-m g,0,0,0)");
}
ParamSpec p_half() {
  return ParamBuilder("wrench_box_half_widths").numbers({10, 10, 10, 0.25, 0.25, 0.25}, 6).range(0, 1e6)
      .unit("N,N,N,N*m,N*m,N*m").doc("half-widths of the task wrench box E");
}
ParamSpec p_frame() {
  return ParamBuilder("wrench_box_frame").word("world", {"world", "grasp"})
      .doc("axes of E: world (the contacts' frame) or grasp (x along the horizontal grasp line, z up)");
}
ParamSpec p_gravity() { return ParamBuilder("gravity").number(9.81).range(0, 100).unit("m/s^2").doc("gravity"); }
ParamSpec p_method() {
  return ParamBuilder("method").word("fast", {"fast", "qhull_reference"})
      .doc("fast: exact facet enumeration of the two-finger sets; qhull_reference: libqhull_r oracle");
}

struct CommonConfig {
  quality::ContactModel model;
  quality::WrenchBox box;
  Method method = Method::Fast;

  void read(const Parameters& p, bool with_box, bool with_method) {
    model.max_grip_force = p.get_double("max_grip_force");
    model.friction_coefficient = p.get_double("friction_coefficient");
    model.moment_friction_coefficient = p.get_double("moment_friction_coefficient");
    if (p.has("gravity")) box.gravity = p.get_double("gravity");
    if (with_box) {
      if (p.is_string("wrench_box_center")) {
        if (p.get_string("wrench_box_center") != "weight")
          throw ConfigError("", "wrench_box_center: expected 6 numbers or 'weight'");
        box.center_is_weight = true;
      } else {
        const auto& c = p.get_doubles("wrench_box_center");
        for (int k = 0; k < 6; ++k) box.center[k] = c[static_cast<std::size_t>(k)];
        box.center_is_weight = false;
      }
      const auto& h = p.get_doubles("wrench_box_half_widths");
      for (int k = 0; k < 6; ++k) box.half_widths[k] = h[static_cast<std::size_t>(k)];
      box.frame = p.get_string("wrench_box_frame") == "grasp" ? quality::BoxFrame::Grasp : quality::BoxFrame::World;
    }
    if (with_method) method = p.get_string("method") == "qhull_reference" ? Method::QhullReference : Method::Fast;
  }
  [[nodiscard]] quality::GraspGeometry geometry(const GraspWrenchInput& g) const {
    return quality::build_geometry(g, model, box);
  }
};

// Remembers the binding facets of recent grasps: cheap, always-valid probe directions.
class RecentNormals {
 public:
  void add(const quality::Vec6& n) {
    if (n.isZero(0)) return;
    normals_.push_front(n);
    if (normals_.size() > 8) normals_.pop_back();
  }
  [[nodiscard]] std::vector<quality::Vec6> list() const { return {normals_.begin(), normals_.end()}; }
  void clear() { normals_.clear(); }
 private:
  std::deque<quality::Vec6> normals_;
};

class EquilibriumRobustness final : public RobustnessIndex {
 public:
  static ParamSchema schema() {
    return {p_fbar(), p_mu_f(), p_mu_n(), p_center(), p_half(), p_frame(), p_gravity(), p_method()};
  }
  [[nodiscard]] std::string unit() const override { return "N"; }
  [[nodiscard]] Better better() const override { return Better::Higher; }
 protected:
  void do_configure(const Parameters& p) override { cfg_.read(p, true, true); }
  IndexResult do_evaluate(const GraspWrenchInput& grasp) override {
    const auto g = cfg_.geometry(grasp);
    return to_result(g, quality::equilibrium_robustness(g, cfg_.method));
  }
  IndexResult do_evaluate_above(const GraspWrenchInput& grasp, double floor) override {
    if (cfg_.method != Method::Fast) return do_evaluate(grasp);
    // Warm start from the recent binding normals, stop once s < floor is proven (s is the score).
    const auto g = cfg_.geometry(grasp);
    std::vector<quality::Vec6> warm = recent_.list();
    for (auto& n : warm) n = quality::direction_from_box_frame(g, n);
    const auto r = quality::equilibrium_robustness_warm(g, warm, floor);
    if (r.proven_below) {
      // The direction that proved it is a valid bound direction for the neighbours too.
      recent_.add(quality::direction_in_box_frame(g, r.binding_normal));
      IndexResult out;
      out.score = r.s;
      out.unit = "N";
      out.proven_below = true;
      return out;
    }
    return to_result(g, r);
  }
  double do_score_upper_bound(const GraspWrenchInput& grasp) override {
    // Recent binding normals are kept in the box frame and mapped into this grasp's.
    const auto g = cfg_.geometry(grasp);
    std::vector<quality::Vec6> dirs = recent_.list();
    for (auto& n : dirs) n = quality::direction_from_box_frame(g, n);
    return quality::robustness_upper_bound(g, dirs);
  }
  // The normals warm-start one search (one object's grasps, whose binding facets are alike);
  // kept across searches they would make its bounds and early exits depend on history.
  void do_begin_search() override { recent_.clear(); }
 private:
  IndexResult to_result(const quality::GraspGeometry& g, const quality::RobustnessResult& r) {
    if (r.case_name == "inside") recent_.add(quality::direction_in_box_frame(g, r.binding_normal));
    IndexResult out;
    out.value = r.s;
    out.score = r.s;
    out.unit = "N";
    out.better = Better::Higher;
    out.case_name = r.case_name;
    out.feasible = r.case_name == "inside";
    return out;
  }
  CommonConfig cfg_;
  RecentNormals recent_;
};

class ScalingFactor final : public RobustnessIndex {
 public:
  static ParamSchema schema() {
    return {p_fbar(), p_mu_f(), p_mu_n(), p_center(), p_half(), p_frame(), p_gravity(), p_method()};
  }
  [[nodiscard]] std::string unit() const override { return "1"; }
  [[nodiscard]] Better better() const override { return Better::Higher; }
 protected:
  void do_configure(const Parameters& p) override { cfg_.read(p, true, true); }
  IndexResult do_evaluate(const GraspWrenchInput& grasp) override {
    const auto g = cfg_.geometry(grasp);
    const double k = quality::scaling_factor(g, cfg_.method);
    const int rank = quality::contact_set_rank(g, cfg_.method);
    IndexResult out;
    out.value = std::isfinite(k) ? k : kNaN;  // +inf (E = {0}) is reported as null
    out.score = std::isfinite(k) ? k : kLargeScore;
    out.unit = "1";
    out.better = Better::Higher;
    out.case_name = rank < 6 ? "degenerate" : (k >= 1 ? "inside" : "outside");
    out.feasible = k >= 1;
    return out;
  }
  double do_score_upper_bound(const GraspWrenchInput& grasp) override {
    const auto g = cfg_.geometry(grasp);
    return quality::scaling_upper_bound(g, {});
  }
 private:
  CommonConfig cfg_;
};

class NetForce final : public RobustnessIndex {
 public:
  static ParamSchema schema() { return {p_fbar(), p_mu_f(), p_mu_n(), p_gravity()}; }
  [[nodiscard]] std::string unit() const override { return "N"; }
  [[nodiscard]] Better better() const override { return Better::Lower; }
 protected:
  void do_configure(const Parameters& p) override { cfg_.read(p, false, false); }
  IndexResult do_evaluate(const GraspWrenchInput& grasp) override {
    const auto r = quality::net_force(cfg_.geometry(grasp));
    IndexResult out;
    out.value = r.feasible ? r.value : kNaN;
    out.score = r.eta;
    out.unit = "N";
    out.better = Better::Lower;
    out.feasible = r.feasible;
    return out;
  }
  double do_score_upper_bound(const GraspWrenchInput&) override {
    // Each newton of normal force delivers at most sqrt(1 + mu_f^2) N of net force.
    return std::sqrt(1.0 + cfg_.model.friction_coefficient * cfg_.model.friction_coefficient);
  }
 private:
  CommonConfig cfg_;
};

class FerrariCanny final : public RobustnessIndex {
 public:
  static ParamSchema schema() { return {p_mu_f(), p_mu_n(), p_method()}; }
  [[nodiscard]] std::string unit() const override { return "1"; }
  [[nodiscard]] Better better() const override { return Better::Higher; }
 protected:
  void do_configure(const Parameters& p) override {
    cfg_.model.friction_coefficient = p.get_double("friction_coefficient");
    cfg_.model.moment_friction_coefficient = p.get_double("moment_friction_coefficient");
    cfg_.method = p.get_string("method") == "qhull_reference" ? Method::QhullReference : Method::Fast;
  }
  IndexResult do_evaluate(const GraspWrenchInput& grasp) override {
    const auto g = cfg_.geometry(grasp);
    const double eps = quality::ferrari_canny_l1(g, cfg_.method);
    IndexResult out;
    out.value = eps;
    out.score = eps;
    out.unit = "1";
    out.better = Better::Higher;
    out.case_name = quality::contact_set_rank(g, cfg_.method) < 6 ? "degenerate" : (eps > 0 ? "inside" : "outside");
    out.feasible = eps > 0;
    return out;
  }
 private:
  CommonConfig cfg_;
};

}  // namespace

PILEGRASP_PLUGIN_LIBRARY(
    pilegrasp::make_plugin_entry<EquilibriumRobustness>("equilibrium_robustness", "1.0.0",
        "signed distance s [N] of the task wrench box to the boundary of the mapped contact set (paper §4.4)"),
    pilegrasp::make_plugin_entry<NetForce>("net_force", "1.0.0",
        "minimum total grip force N* [N] balancing the weight (LP over the inscribed polytope)"),
    pilegrasp::make_plugin_entry<ScalingFactor>("scaling_factor", "1.0.0",
        "largest k with k*E inside C' (Pollard / Borst)"),
    pilegrasp::make_plugin_entry<FerrariCanny>("ferrari_canny", "1.0.0",
        "Ferrari-Canny epsilon on the L1 grasp wrench space, per newton of normal force"))
