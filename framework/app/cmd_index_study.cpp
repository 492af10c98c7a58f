// `pilegrasp index-study --config configs/index_study.yaml --grasps N --seed S --out DIR [--jobs J]`
// (issue 9): does a robustness index predict the physical robustness of a grasp?
// For single objects at random settled poses, the planner's own hypotheses (camera frame ->
// segmenter -> sampler -> filters) are spread over the range of the primary index, every index of
// `quality.indices` is computed on the perceived contour and on the true footprint, and each
// grasp is executed by the cell's physics probe (Cell::probe_grasp): lift, then a slowly ramped
// disturbance wrench per direction until slip. Writes DIR/study.json and DIR/scatter_<index>.svg.
//
// Perceived vs true: the executed grasp is always the perceived one (what the planner would
// run). Its "true" index values come from the hypothesis the same sampler generates on the
// ground-truth footprint (true outline, holes, top height, centre of mass and mass) that is
// nearest in centre position among those of (nearly) the same yaw; grasps without such a
// match within study.match_distance have no true value.
#include "command.hpp"
#include "run_output.hpp"

#include <pilegrasp/host.hpp>
#include <pilegrasp/planner.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <numeric>
#include <random>
#include <sstream>
#include <thread>

namespace pilegrasp::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Wrench = Eigen::Matrix<double, 6, 1>;
constexpr double kPi = 3.141592653589793;

ParamSchema study_schema() {
  return {
      ParamBuilder("objects").words({"paper11", "random"}).doc("object specs, alternated per placement (sim: paper11 | random | random:N | DIR)"),
      ParamBuilder("grasps_per_object").integer(8).range(1, 100).doc("hypotheses probed per placement, spread over the primary index's ranks"),
      ParamBuilder("primary_index").word("robustness").doc("quality.indices entry whose ranks spread the chosen grasps"),
      ParamBuilder("random_directions").integer(6).range(0, 200).doc("seeded random 6D directions in addition to the 12 signed axes"),
      ParamBuilder("torque_length").number(0.025).range(1e-4, 1).unit("m").doc("rho: torque = magnitude * rho (the wrench box's 0.25 N m / 10 N)"),
      ParamBuilder("ramp_rate").number(150).range(1, 1e4).unit("N/s").doc("disturbance ramp rate (quasi-static)"),
      ParamBuilder("max_magnitude").number(500).range(1, 1e5).unit("N").doc("ramp end; a direction holding to here is censored at this value"),
      ParamBuilder("slip_distance").number(0.002).range(1e-5, 0.05).unit("m").doc("object motion relative to the pads that counts as slip"),
      ParamBuilder("slip_angle").number(0.035).range(1e-4, 1).unit("rad").doc("object rotation relative to the pads that counts as slip"),
      ParamBuilder("grip_force").number(0).range(0, 1e4).unit("N").doc("per finger; 0 = the gripper description's max_grip_force"),
      ParamBuilder("lift_height").number(0.10).range(0.01, 0.5).unit("m").doc("lift before the disturbance"),
      ParamBuilder("match_distance").number(0.005).range(0, 0.1).unit("m").doc("max centre distance of the matched true-footprint hypothesis"),
      ParamBuilder("match_yaw_deg").number(6).range(0, 90).unit("deg").doc("max yaw difference of the matched true-footprint hypothesis"),
      ParamBuilder("bootstrap").integer(1000).range(10, 100000).doc("bootstrap resamples for the Spearman interval"),
  };
}

const bool kSectionsRegistered = [] {
  register_plugin_map_section("quality", "indices", PluginKind::RobustnessIndex);
  register_config_section("study", study_schema());
  return true;
}();

struct StudySettings {
  std::vector<std::string> objects;
  int grasps_per_object = 8;
  std::string primary;
  ProbeOptions probe;
  double match_distance = 0.005, match_yaw = 0.1;
  int bootstrap = 1000;
};

struct IndexValues {
  std::map<std::string, IndexResult> by_index;
};

struct GraspRecord {
  int placement = 0;
  std::string object;
  GraspHypothesis grasp;
  IndexValues perceived;
  std::optional<IndexValues> truth;
  double match_distance = kNaN, match_yaw = kNaN;
  ProbeResult probe;
  double measured = 0.0;
  double wall_s = 0.0;
};

struct PlacementRecord {
  int placement = 0;
  std::string spec, object;
  std::uint64_t seed = 0;
  int segments = 0;
  int hypotheses = 0, feasible = 0, true_hypotheses = 0;
  std::string error;
  std::vector<GraspRecord> grasps;
  double wall_s = 0.0;
};

struct Worker {
  Pipeline pipeline;
  Devices devices;
  std::vector<std::pair<std::string, PluginHandle<RobustnessIndex>>> indices;
};

double yaw_difference(double a, double b) {
  double d = std::fmod(std::abs(a - b), kPi);
  return std::min(d, kPi - d);
}

IndexValues evaluate_all(Worker& w, const GraspHypothesis& g) {
  IndexValues v;
  for (auto& [name, index] : w.indices) {
    try {
      v.by_index[name] = index->evaluate(g.wrench_input());
    } catch (const InputError& e) {
      IndexResult r;
      r.case_name = std::string("invalid: ") + e.what();
      v.by_index[name] = r;
    }
  }
  return v;
}

DetectedObject object_from_footprint(const TrueFootprint& fp) {
  DetectedObject o;
  o.id = 0;
  o.polygon_m = fp.outer;
  o.holes_m = fp.holes;
  auto area = [](const Polygon2d& p) {
    double a = 0;
    for (std::size_t i = 0; i < p.size(); ++i) a += p[i].x() * p[(i + 1) % p.size()].y() - p[(i + 1) % p.size()].x() * p[i].y();
    return a / 2;
  };
  o.area_m2 = area(fp.outer);
  for (const auto& h : fp.holes) o.area_m2 -= std::abs(area(h));
  o.top_height_m = fp.top_height_m;
  o.centroid_m = fp.centre_of_mass;
  o.volume_m3 = o.area_m2 * fp.top_height_m;
  return o;
}

PlacementRecord run_placement(Worker& w, const StudySettings& s, const GripperDescription& gripper, int placement,
                              std::uint64_t seed) {
  const auto t0 = std::chrono::steady_clock::now();
  PlacementRecord rec;
  rec.placement = placement;
  rec.spec = s.objects[static_cast<std::size_t>(placement) % s.objects.size()];
  rec.seed = seed;
  Cell& cell = *w.devices.cell;
  const Status placed = cell.place_single_object(rec.spec, seed);
  if (!placed.ok()) {
    rec.error = placed.message;
    return rec;
  }
  const auto fps = cell.true_footprints();
  if (!fps || fps->empty()) {
    rec.error = "the cell gave no true footprint";
    return rec;
  }
  rec.object = fps->front().name;
  auto frame = w.devices.camera->grab(std::chrono::milliseconds(5000));
  if (!frame.ok()) {
    rec.error = "camera: " + frame.status().message;
    return rec;
  }
  // Perceived: as the planner does it (segmenter -> sampler -> filters), largest segment.
  Scene scene;
  scene.frame = &frame.value();
  scene.objects = w.pipeline.segmenter->segment(frame.value());
  scene.gripper = gripper;
  scene.reachable = [&cell](const Pose& p) { return cell.reachable(p); };
  rec.segments = static_cast<int>(scene.objects.size());
  if (scene.objects.empty()) {
    rec.error = "segmenter found no object";
    return rec;
  }
  const auto largest = std::max_element(scene.objects.begin(), scene.objects.end(),
                                        [](const DetectedObject& a, const DetectedObject& b) { return a.area_m2 < b.area_m2; });
  std::vector<GraspHypothesis> hyps = w.pipeline.sampler->sample(scene, *largest);
  rec.hypotheses = static_cast<int>(hyps.size());
  for (auto& f : w.pipeline.filters) f->apply(scene, hyps);
  std::vector<std::pair<GraspHypothesis, IndexValues>> feasible;
  for (const auto& h : hyps)
    if (!h.rejected()) feasible.emplace_back(h, evaluate_all(w, h));
  rec.feasible = static_cast<int>(feasible.size());
  if (feasible.empty()) {
    rec.error = "no hypothesis survived the filters";
    return rec;
  }
  // Spread over the primary index's ranks: evenly spaced positions in the sorted list.
  std::stable_sort(feasible.begin(), feasible.end(), [&](const auto& a, const auto& b) {
    return a.second.by_index.at(s.primary).score > b.second.by_index.at(s.primary).score;
  });
  std::vector<std::size_t> chosen;
  const std::size_t n = feasible.size(), k = static_cast<std::size_t>(s.grasps_per_object);
  if (n <= k) {
    chosen.resize(n);
    std::iota(chosen.begin(), chosen.end(), 0);
  } else {
    for (std::size_t j = 0; j < k; ++j) chosen.push_back(k == 1 ? 0 : static_cast<std::size_t>(std::lround(static_cast<double>(j) * (n - 1) / (k - 1))));
  }
  // True: the same sampler on the ground-truth footprint, with the true centre of mass and mass.
  Scene true_scene;
  true_scene.objects = {object_from_footprint(fps->front())};
  true_scene.gripper = gripper;
  std::vector<GraspHypothesis> true_hyps = w.pipeline.sampler->sample(true_scene, true_scene.objects.front());
  for (auto& h : true_hyps) {
    h.object_centroid = fps->front().centre_of_mass;
    h.object_mass_kg = fps->front().mass_kg;
  }
  rec.true_hypotheses = static_cast<int>(true_hyps.size());
  for (std::size_t c : chosen) {
    const auto tg = std::chrono::steady_clock::now();
    GraspRecord g;
    g.placement = placement;
    g.object = rec.object;
    g.grasp = feasible[c].first;
    g.perceived = feasible[c].second;
    const GraspHypothesis* match = nullptr;
    double best = 1e9;
    for (const auto& h : true_hyps) {
      const double dyaw = yaw_difference(h.yaw_rad, g.grasp.yaw_rad);
      if (dyaw > s.match_yaw) continue;
      const double dist = (h.centre.head<2>() - g.grasp.centre.head<2>()).norm();
      if (dist < best) best = dist, match = &h;
    }
    if (match && best <= s.match_distance) {
      g.truth = evaluate_all(w, *match);
      g.match_distance = best;
      g.match_yaw = yaw_difference(match->yaw_rad, g.grasp.yaw_rad);
    }
    auto probe = cell.probe_grasp(g.grasp, s.probe);
    if (!probe.ok()) {
      rec.error = "probe: " + probe.status().message;
      return rec;
    }
    g.probe = probe.value();
    if (g.probe.lifted) {
      g.measured = std::numeric_limits<double>::infinity();
      for (const auto& d : g.probe.directions) g.measured = std::min(g.measured, d.magnitude_n);
    }
    g.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tg).count();
    rec.grasps.push_back(std::move(g));
  }
  rec.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rec;
}

// ---- statistics --------------------------------------------------------------------------

std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double avg = (static_cast<double>(i) + static_cast<double>(j)) / 2 + 1;  // ties share the mean rank
    for (std::size_t k = i; k <= j; ++k) r[order[k]] = avg;
    i = j + 1;
  }
  return r;
}

double pearson(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  if (x.size() < 3) return kNaN;
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n, my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : kNaN;
}

double spearman(const std::vector<double>& x, const std::vector<double>& y) { return pearson(ranks(x), ranks(y)); }

/// Mann-Whitney AUC of `score` for `positive` (ties count half).
double auc(const std::vector<double>& score, const std::vector<bool>& positive) {
  std::vector<double> r = ranks(score);
  double n_pos = 0, rank_sum = 0;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (positive[i]) ++n_pos, rank_sum += r[i];
  const double n_neg = static_cast<double>(r.size()) - n_pos;
  if (n_pos == 0 || n_neg == 0) return kNaN;
  return (rank_sum - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg);
}

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json analyse(const std::vector<const GraspRecord*>& grasps, const std::string& index, bool truth, int bootstrap,
             std::uint64_t seed, std::vector<std::array<double, 2>>& points) {
  std::vector<double> x, y;
  std::vector<bool> lifted;
  std::vector<int> placement;
  std::vector<double> value;
  for (const GraspRecord* g : grasps) {
    const IndexValues* v = truth ? (g->truth ? &*g->truth : nullptr) : &g->perceived;
    if (!v) continue;
    const IndexResult& r = v->by_index.at(index);
    if (!std::isfinite(r.score)) continue;
    x.push_back(r.score);
    y.push_back(g->measured);
    lifted.push_back(g->probe.lifted);
    placement.push_back(g->placement);
    value.push_back(r.value);
    points.push_back({r.score, g->measured});
  }
  json out;
  out["n"] = x.size();
  const double rho = spearman(x, y);
  out["spearman"] = num(rho);
  std::mt19937_64 rng(seed);
  std::vector<double> boot;
  if (x.size() >= 3) {
    std::uniform_int_distribution<std::size_t> pick(0, x.size() - 1);
    for (int b = 0; b < bootstrap; ++b) {
      std::vector<double> bx, by;
      for (std::size_t i = 0; i < x.size(); ++i) {
        const std::size_t k = pick(rng);
        bx.push_back(x[k]);
        by.push_back(y[k]);
      }
      const double r = spearman(bx, by);
      if (std::isfinite(r)) boot.push_back(r);
    }
  }
  if (boot.size() >= 10) {
    std::sort(boot.begin(), boot.end());
    auto q = [&](double p) { return boot[static_cast<std::size_t>(std::floor(p * static_cast<double>(boot.size() - 1)))]; };
    out["spearman_ci"] = {q(0.025), q(0.975)};
  } else {
    out["spearman_ci"] = {nullptr, nullptr};
  }
  out["auc"] = num(auc(x, lifted));
  // Top-1: per placement, is the index's best grasp (ties: first in rank order) one of the
  // placement's most robust measured grasps?
  std::map<int, std::vector<std::size_t>> by_place;
  for (std::size_t i = 0; i < x.size(); ++i) by_place[placement[i]].push_back(i);
  int objects = 0, agree = 0;
  for (const auto& [p, idx] : by_place) {
    if (idx.size() < 2) continue;
    std::size_t best = idx.front();
    double max_measured = -1;
    for (std::size_t i : idx) {
      if (x[i] > x[best]) best = i;
      max_measured = std::max(max_measured, y[i]);
    }
    ++objects;
    if (y[best] >= max_measured * (1 - 1e-9)) ++agree;
  }
  out["top1_agreement"] = objects ? json(static_cast<double>(agree) / objects) : json(nullptr);
  out["top1_objects"] = objects;
  // Calibration in newtons (value > 0): measured = a * value + b, and the median ratio.
  std::vector<double> cs, cm, ratio;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::isfinite(value[i]) && value[i] > 0) cs.push_back(value[i]), cm.push_back(y[i]), ratio.push_back(y[i] / value[i]);
  json cal;
  cal["n"] = cs.size();
  if (cs.size() >= 3) {
    const double n = static_cast<double>(cs.size());
    const double ms = std::accumulate(cs.begin(), cs.end(), 0.0) / n, mm = std::accumulate(cm.begin(), cm.end(), 0.0) / n;
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < cs.size(); ++i) sxy += (cs[i] - ms) * (cm[i] - mm), sxx += (cs[i] - ms) * (cs[i] - ms);
    const double a = sxx > 0 ? sxy / sxx : kNaN;
    std::sort(ratio.begin(), ratio.end());
    cal["slope"] = num(a);
    cal["intercept"] = num(mm - a * ms);
    cal["median_measured_over_value"] = num(ratio[ratio.size() / 2]);
    cal["spearman"] = num(spearman(cs, cm));
  }
  out["calibration"] = cal;
  return out;
}

void write_svg(const std::string& path, const std::string& index, const std::vector<std::array<double, 2>>& perceived,
               const std::vector<std::array<double, 2>>& truth, const json& stats) {
  double x0 = 1e300, x1 = -1e300, y1 = 0;
  for (const auto* set : {&perceived, &truth})
    for (const auto& p : *set) x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]), y1 = std::max(y1, p[1]);
  if (x0 > x1) x0 = 0, x1 = 1;
  if (x1 - x0 < 1e-12) x1 = x0 + 1;
  if (y1 <= 0) y1 = 1;
  const double W = 640, H = 440, L = 70, R = 20, T = 40, B = 50;
  auto px = [&](double x) { return L + (x - x0) / (x1 - x0) * (W - L - R); };
  auto py = [&](double y) { return H - B - y / y1 * (H - T - B); };
  std::ofstream f(path);
  f << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<line x1=\"" << L << "\" y1=\"" << H - B << "\" x2=\"" << W - R << "\" y2=\"" << H - B << "\" stroke=\"black\"/>\n"
    << "<line x1=\"" << L << "\" y1=\"" << T << "\" x2=\"" << L << "\" y2=\"" << H - B << "\" stroke=\"black\"/>\n";
  for (int i = 0; i <= 4; ++i) {
    const double xv = x0 + (x1 - x0) * i / 4, yv = y1 * i / 4;
    f << "<text x=\"" << px(xv) << "\" y=\"" << H - B + 16 << "\" text-anchor=\"middle\">" << std::setprecision(3) << xv << "</text>\n"
      << "<text x=\"" << L - 6 << "\" y=\"" << py(yv) + 4 << "\" text-anchor=\"end\">" << std::setprecision(3) << yv << "</text>\n";
  }
  auto fmt = [&](const char* src) {
    std::ostringstream s;
    const json& j = stats[src];
    s << src << ": rho " << (j["spearman"].is_number() ? std::to_string(j["spearman"].get<double>()).substr(0, 5) : "n/a");
    return s.str();
  };
  f << "<text x=\"" << W / 2 << "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">" << index << " score vs measured robustness</text>\n"
    << "<text x=\"" << W / 2 << "\" y=\"" << H - 12 << "\" text-anchor=\"middle\">index score</text>\n"
    << "<text x=\"16\" y=\"" << H / 2 << "\" transform=\"rotate(-90 16 " << H / 2 << ")\" text-anchor=\"middle\">measured robustness (N)</text>\n"
    << "<circle cx=\"" << W - 190 << "\" cy=\"" << T + 6 << "\" r=\"4\" fill=\"#1f77b4\"/><text x=\"" << W - 180 << "\" y=\"" << T + 10
    << "\">" << fmt("perceived") << "</text>\n"
    << "<rect x=\"" << W - 194 << "\" y=\"" << T + 18 << "\" width=\"8\" height=\"8\" fill=\"#ff7f0e\"/><text x=\"" << W - 180 << "\" y=\""
    << T + 26 << "\">" << fmt("true") << "</text>\n";
  for (const auto& p : perceived)
    f << "<circle cx=\"" << px(p[0]) << "\" cy=\"" << py(p[1]) << "\" r=\"3\" fill=\"#1f77b4\" fill-opacity=\"0.6\"/>\n";
  for (const auto& p : truth)
    f << "<rect x=\"" << px(p[0]) - 3 << "\" y=\"" << py(p[1]) - 3 << "\" width=\"6\" height=\"6\" fill=\"#ff7f0e\" fill-opacity=\"0.5\"/>\n";
  f << "</svg>\n";
}

json index_values_json(const IndexValues& v) {
  json j;
  for (const auto& [name, r] : v.by_index)
    j[name] = {{"value", num(r.value)}, {"score", num(r.score)}, {"feasible", r.feasible}, {"case", r.case_name}};
  return j;
}

json grasp_json(const GraspRecord& g) {
  json contacts = json::array();
  for (const auto& c : g.grasp.contacts)
    contacts.push_back({{"position", {c.position.x(), c.position.y(), c.position.z()}}, {"normal", {c.normal.x(), c.normal.y(), c.normal.z()}}});
  json dirs = json::array();
  for (const auto& d : g.probe.directions)
    dirs.push_back({{"magnitude", d.magnitude_n}, {"censored", d.censored}, {"dropped", d.dropped}});
  return {{"placement", g.placement},
          {"object", g.object},
          {"centre", {g.grasp.centre.x(), g.grasp.centre.y(), g.grasp.centre.z()}},
          {"yaw", g.grasp.yaw_rad},
          {"width", g.grasp.width_m},
          {"contacts", contacts},
          {"centroid", {g.grasp.object_centroid.x(), g.grasp.object_centroid.y(), g.grasp.object_centroid.z()}},
          {"mass", g.grasp.object_mass_kg},
          {"perceived", index_values_json(g.perceived)},
          {"true", g.truth ? index_values_json(*g.truth) : json(nullptr)},
          {"match_distance", num(g.match_distance)},
          {"match_yaw", num(g.match_yaw)},
          {"lifted", g.probe.lifted},
          {"lift_rise", g.probe.lift_rise_m},
          {"directions", dirs},
          {"measured", g.measured},
          {"sim_seconds", g.probe.sim_seconds},
          {"wall_seconds", g.wall_s}};
}

struct StudyOptions {
  std::string config, out;
  std::vector<std::string> sets;
  int grasps = 500;
  std::uint64_t seed = 1;
  int jobs = 1;
};

int run_study(const StudyOptions& o, const GlobalOptions& globals) {
  Host host = load_host(o.config, o.sets, globals.plugin_paths);
  const auto section = host.config.plugin_maps.find("quality.indices");
  if (section == host.config.plugin_maps.end() || section->second.empty())
    throw ConfigError(o.config, "quality.indices: no indices configured");
  if (!host.config.gripper) throw ConfigError(o.config, "gripper: a gripper description is required");
  const auto sec = host.config.sections.find("study");
  const Parameters params = sec != host.config.sections.end() ? sec->second : Parameters::defaults(study_schema());
  StudySettings s;
  s.objects = params.get_strings("objects");
  if (s.objects.empty()) throw ConfigError(o.config, "study.objects: empty");
  s.grasps_per_object = static_cast<int>(params.get_int("grasps_per_object"));
  s.primary = params.get_string("primary_index");
  if (!section->second.count(s.primary))
    throw ConfigError(o.config, "study.primary_index: '" + s.primary + "' is not an entry of quality.indices");
  s.probe.torque_length_m = params.get_double("torque_length");
  s.probe.ramp_rate_n_per_s = params.get_double("ramp_rate");
  s.probe.max_magnitude_n = params.get_double("max_magnitude");
  s.probe.slip_distance_m = params.get_double("slip_distance");
  s.probe.slip_angle_rad = params.get_double("slip_angle");
  s.probe.grip_force_n = params.get_double("grip_force");
  s.probe.lift_height_m = params.get_double("lift_height");
  s.match_distance = params.get_double("match_distance");
  s.match_yaw = params.get_double("match_yaw_deg") * kPi / 180;
  s.bootstrap = static_cast<int>(params.get_int("bootstrap"));
  // Directions: the 12 signed axes of the wrench box, then seeded random unit 6D directions.
  for (int axis = 0; axis < 6; ++axis)
    for (int sign : {1, -1}) {
      Wrench d = Wrench::Zero();
      d[axis] = sign;
      s.probe.directions.push_back(d);
    }
  std::mt19937_64 dir_rng(o.seed ^ 0x9E3779B97F4A7C15ULL);
  std::normal_distribution<double> gauss(0, 1);
  for (int i = 0; i < params.get_int("random_directions"); ++i) {
    Wrench d;
    for (int k = 0; k < 6; ++k) d[k] = gauss(dir_rng);
    s.probe.directions.push_back(d.normalized());
  }
  // Index and physics must describe the same gripper: the probe squeezes with study.grip_force
  // (0: the gripper description's max_grip_force) on pads with the description's friction and
  // torsional friction (MuJoCo condim-4 coefficients, both per newton of normal force, the
  // torsional one in m like the index's mu_n). An index configured otherwise is an error.
  const GripperDescription& described = *host.config.gripper;
  const double physics_force = s.probe.grip_force_n > 0 ? s.probe.grip_force_n : described.max_grip_force;
  for (const auto& [name, sel] : section->second) {
    const std::pair<const char*, double> expected[] = {{"max_grip_force", physics_force},
                                                       {"friction_coefficient", described.friction_coefficient},
                                                       {"moment_friction_coefficient", described.moment_friction_coefficient}};
    for (const auto& [key, value] : expected) {
      if (!sel.params.has(key)) continue;
      const double configured = sel.params.get_double(key);
      if (std::abs(configured - value) > 1e-9 * std::max(1.0, std::abs(value)))
        throw ConfigError(o.config, "quality.indices." + name + ".params." + key + " = " + std::to_string(configured) +
                                        " but the simulated grasp uses " + std::to_string(value) +
                                        " (study.grip_force / gripper description): index and physics must match");
    }
  }
  if (o.grasps < 1) throw InputError("--grasps must be >= 1");
  const int jobs = std::clamp(o.jobs, 1, 16);
  // Placements are added in rounds until N grasps exist: some objects leave fewer than
  // grasps_per_object hypotheses after the filters. Grasps are then taken in placement order,
  // so the result does not depend on which job finished first.
  int placements = (o.grasps + s.grasps_per_object - 1) / s.grasps_per_object;
  const int max_placements = 4 * placements + 16;
  std::vector<std::unique_ptr<Worker>> workers;
  for (int j = 0; j < jobs; ++j) {
    auto w = std::make_unique<Worker>();
    w->pipeline = build_pipeline(host, o.seed + static_cast<std::uint64_t>(j));
    w->devices = build_devices(host, o.seed + static_cast<std::uint64_t>(j));
    for (const auto& [name, sel] : section->second) {
      PluginContext ctx;
      ctx.instance_name = "quality.indices." + name;
      w->indices.emplace_back(name, create_selected<RobustnessIndex>(host, sel, ctx));
    }
    workers.push_back(std::move(w));
  }
  const GripperDescription gripper = *host.config.gripper;
  std::vector<PlacementRecord> records(static_cast<std::size_t>(placements));
  int round_begin = 0;
  std::atomic<int> next{0}, done{0}, grasps_done{0};
  std::mutex log_mutex;
  const auto t0 = std::chrono::steady_clock::now();
  auto work = [&](Worker& w) {
    for (int p = next++; p < placements; p = next++) {
      if (p < round_begin) continue;
      try {
        records[static_cast<std::size_t>(p)] = run_placement(w, s, gripper, p, o.seed * 100003ULL + static_cast<std::uint64_t>(p));
      } catch (const std::exception& e) {
        records[static_cast<std::size_t>(p)].placement = p;
        records[static_cast<std::size_t>(p)].error = e.what();
      }
      grasps_done += static_cast<int>(records[static_cast<std::size_t>(p)].grasps.size());
      const int finished = ++done;
      std::lock_guard<std::mutex> lock(log_mutex);
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::cerr << "index-study: placement " << finished << "/" << placements << " (" << records[static_cast<std::size_t>(p)].object
                << ", " << records[static_cast<std::size_t>(p)].grasps.size() << " grasps"
                << (records[static_cast<std::size_t>(p)].error.empty() ? "" : ", " + records[static_cast<std::size_t>(p)].error)
                << "), " << grasps_done << " grasps in " << static_cast<int>(el) << " s\n";
    }
  };
  for (;;) {
    next = round_begin;
    std::vector<std::thread> threads;
    for (int j = 1; j < jobs; ++j) threads.emplace_back(work, std::ref(*workers[static_cast<std::size_t>(j)]));
    work(*workers[0]);
    for (auto& t : threads) t.join();
    const int have = grasps_done.load();
    if (have >= o.grasps || placements >= max_placements) break;
    const double per_placement = std::max(1.0, static_cast<double>(have) / placements);
    const int more = std::max(1, static_cast<int>(std::ceil((o.grasps - have) / per_placement)));
    round_begin = placements;
    placements = std::min(max_placements, placements + more);
    records.resize(static_cast<std::size_t>(placements));
    std::cerr << "index-study: " << have << " of " << o.grasps << " grasps after " << round_begin << " placements, adding "
              << placements - round_begin << "\n";
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<const GraspRecord*> grasps;
  for (const auto& r : records)
    for (const auto& g : r.grasps)
      if (static_cast<int>(grasps.size()) < o.grasps) grasps.push_back(&g);
  fs::create_directories(o.out);
  json doc;
  doc["config"] = o.config;
  doc["seed"] = o.seed;
  doc["jobs"] = jobs;
  doc["grasps_requested"] = o.grasps;
  doc["grasps"] = json::array();
  for (const GraspRecord* g : grasps) doc["grasps"].push_back(grasp_json(*g));
  doc["placements"] = json::array();
  for (const auto& r : records)
    doc["placements"].push_back({{"placement", r.placement}, {"spec", r.spec}, {"object", r.object}, {"seed", r.seed},
                                 {"segments", r.segments}, {"hypotheses", r.hypotheses}, {"feasible", r.feasible},
                                 {"true_hypotheses", r.true_hypotheses}, {"grasps", r.grasps.size()}, {"error", r.error},
                                 {"wall_seconds", r.wall_s}});
  json dirs = json::array();
  for (const auto& d : s.probe.directions) dirs.push_back({d[0], d[1], d[2], d[3], d[4], d[5]});
  int lifted = 0;
  for (const GraspRecord* g : grasps) lifted += g->probe.lifted ? 1 : 0;
  doc["probe"] = {{"directions", dirs}, {"torque_length", s.probe.torque_length_m}, {"ramp_rate", s.probe.ramp_rate_n_per_s},
                  {"max_magnitude", s.probe.max_magnitude_n}, {"slip_distance", s.probe.slip_distance_m},
                  {"slip_angle", s.probe.slip_angle_rad},
                  {"grip_force", s.probe.grip_force_n > 0 ? s.probe.grip_force_n : gripper.max_grip_force}};
  doc["summary"] = {{"grasps", grasps.size()}, {"lifted", lifted}, {"wall_seconds", wall},
                    {"wall_seconds_per_grasp", grasps.empty() ? 0.0 : wall / static_cast<double>(grasps.size())}};
  std::uint64_t boot_seed = o.seed;
  for (const auto& [name, sel] : section->second) {
    std::vector<std::array<double, 2>> pp, tp;
    doc["indices"][name]["plugin"] = sel.plugin;
    doc["indices"][name]["perceived"] = analyse(grasps, name, false, s.bootstrap, ++boot_seed, pp);
    doc["indices"][name]["true"] = analyse(grasps, name, true, s.bootstrap, ++boot_seed, tp);
    write_svg((fs::path(o.out) / ("scatter_" + name + ".svg")).string(), name, pp, tp, doc["indices"][name]);
  }
  std::ofstream(fs::path(o.out) / "study.json") << doc.dump(1) << "\n";
  std::cout << "index-study: " << grasps.size() << " grasps (" << lifted << " lifted) in " << wall << " s\n";
  for (const auto& [name, sel] : section->second)
    for (const char* src : {"perceived", "true"}) {
      const json& j = doc["indices"][name][src];
      std::cout << "  " << name << " " << src << ": spearman " << j["spearman"].dump() << " ci " << j["spearman_ci"].dump()
                << " auc " << j["auc"].dump() << " top1 " << j["top1_agreement"].dump() << " (n " << j["n"].dump() << ")\n";
    }
  std::cout << "wrote " << (fs::path(o.out) / "study.json").string() << "\n";
  return grasps.empty() ? 1 : 0;
}

void setup_index_study(CLI::App& root, GlobalOptions& globals, std::function<void(int)> set_exit) {
  auto* cmd = root.add_subcommand("index-study", "measure grasp robustness in simulation and test which index predicts it");
  auto o = std::make_shared<StudyOptions>();
  cmd->add_option("--config", o->config, "config with quality.indices, a simulated cell and a study section")->required();
  cmd->add_option("--grasps", o->grasps, "number of grasps (default 500)");
  cmd->add_option("--seed", o->seed, "seed of placements and random directions");
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_option("--jobs", o->jobs, "parallel simulated cells (threads)");
  cmd->add_option("--set", o->sets, "override KEY.PATH=YAML_VALUE (repeatable)");
  cmd->callback([&globals, o, set_exit] { set_exit(run_study(*o, globals)); });
}

}  // namespace

PILEGRASP_REGISTER_COMMAND(index_study, setup_index_study);

}  // namespace pilegrasp::app
