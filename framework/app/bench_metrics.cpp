#include "bench_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <sstream>

namespace pilegrasp::app {

using nlohmann::json;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

BoxStats box_stats(std::vector<double> v) {
  BoxStats b;
  b.n = v.size();
  if (v.empty()) return b;
  std::sort(v.begin(), v.end());
  b.median = quantile(v, 0.5);
  b.q1 = quantile(v, 0.25);
  b.q3 = quantile(v, 0.75);
  const double iqr = b.q3 - b.q1;
  const double lo = b.q1 - 1.5 * iqr, hi = b.q3 + 1.5 * iqr;
  b.whisker_low = b.q3;
  b.whisker_high = b.q1;
  for (double x : v) {
    if (x < lo || x > hi) b.outliers.push_back(x);
    else {
      b.whisker_low = std::min(b.whisker_low, x);
      b.whisker_high = std::max(b.whisker_high, x);
    }
  }
  return b;
}

namespace {

json box_json(const BoxStats& b) {
  return {{"n", b.n}, {"median", b.median}, {"q1", b.q1}, {"q3", b.q3}, {"whisker_low", b.whisker_low},
          {"whisker_high", b.whisker_high}, {"outliers", b.outliers}};
}

double mean(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// Paired bootstrap of the mean difference over piles present in both variants.
json paired_diff(const std::vector<double>& a, const std::vector<double>& b, std::mt19937_64& rng, int samples) {
  std::vector<double> d;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i)
    if (std::isfinite(a[i]) && std::isfinite(b[i])) d.push_back(a[i] - b[i]);
  if (d.empty()) return {{"diff", nullptr}, {"ci_low", nullptr}, {"ci_high", nullptr}, {"n", 0}, {"method", "paired bootstrap"}};
  std::uniform_int_distribution<std::size_t> pick(0, d.size() - 1);
  std::vector<double> means;
  means.reserve(static_cast<std::size_t>(samples));
  for (int s = 0; s < samples; ++s) {
    double sum = 0;
    for (std::size_t i = 0; i < d.size(); ++i) sum += d[pick(rng)];
    means.push_back(sum / static_cast<double>(d.size()));
  }
  return {{"diff", mean(d)},
          {"ci_low", quantile(means, 0.025)},
          {"ci_high", quantile(means, 0.975)},
          {"n", d.size()},
          {"method", "paired bootstrap of the mean difference over piles, " + std::to_string(samples) + " resamples, 95% percentile CI"}};
}

}  // namespace

json summarize(const std::vector<json>& piles, const std::vector<std::string>& order, std::uint64_t bootstrap_seed,
               int bootstrap_samples) {
  json out;
  out["variants"] = json::object();
  out["variant_order"] = order;
  // Per variant, per pile index, for pairing.
  std::map<std::string, std::map<int, const json*>> by_variant;
  for (const auto& p : piles) by_variant[p["variant"].get<std::string>()][p["pile"].get<int>()] = &p;

  for (const auto& name : order) {
    const auto& recs = by_variant[name];
    std::vector<double> success_per_pile, attempts_per_object_cleared, attempts_to_clear, plan_ms;
    long successes = 0, attempts = 0, left = 0, removed = 0, objects = 0, failed = 0, doubles = 0, ghosts = 0, pushed = 0,
         cleared = 0, ge9 = 0, contour_failures = 0, ghost_failures = 0;
    std::map<std::string, int> stop_reasons;
    json faults = json::array();  // the piles that stopped on a fault, with the device's message
    std::map<int, int> removed_hist, doubles_hist, failed_hist;
    for (const auto& [k, pp] : recs) {
      const json& p = *pp;
      const long n_obj = p["objects"], n_att = p["attempts"], n_left = p["left"], n_succ = p["successes"];
      successes += n_succ;
      attempts += n_att;
      left += n_left;
      removed += p["removed"].get<long>();
      objects += n_obj;
      failed += p["failed"].get<long>();
      doubles += p["doubles"].get<long>();
      ghosts += p["ghost_attempts"].get<long>();
      pushed += p["pushed_out"].get<long>();
      contour_failures += p.value("contour_failures", 0L);
      ghost_failures += p.value("ghost_failures", 0L);
      const bool c = p["cleared"];
      cleared += c ? 1 : 0;
      ge9 += p["removed"].get<long>() >= 9 ? 1 : 0;
      stop_reasons[p["stop_reason"].get<std::string>()]++;
      if (p["stop_reason"] == "fault") faults.push_back({{"pile", p["pile"]}, {"message", p.value("stop_message", std::string())}});
      removed_hist[p["removed"].get<int>()]++;
      doubles_hist[p["doubles"].get<int>()]++;
      failed_hist[p["failed"].get<int>()]++;
      const double denom = static_cast<double>(n_att + n_left);
      success_per_pile.push_back(denom > 0 ? static_cast<double>(n_succ) / denom : 0.0);
      if (c && n_obj > 0) {
        attempts_per_object_cleared.push_back(static_cast<double>(n_att) / static_cast<double>(n_obj));
        attempts_to_clear.push_back(static_cast<double>(n_att));
      }
      for (const auto& t : p["plan_ms"]) plan_ms.push_back(t.get<double>());
    }
    const double n_piles = static_cast<double>(recs.size());
    json v;
    v["piles"] = recs.size();
    v["grasp_success"] = num(mean(success_per_pile));
    v["grasp_success_pooled"] = num(attempts + left > 0 ? static_cast<double>(successes) / static_cast<double>(attempts + left) : std::nan(""));
    v["piles_cleared"] = num(n_piles > 0 ? static_cast<double>(cleared) / n_piles : std::nan(""));
    v["attempts_per_object"] = num(mean(attempts_per_object_cleared));
    v["attempts"] = attempts;
    v["successes"] = successes;
    v["failed_grasps"] = failed;
    v["double_grasps"] = doubles;
    v["ghost_attempts"] = ghosts;
    v["failures_on_ghosts"] = ghost_failures;
    v["failures_on_real_objects"] = contour_failures;
    v["objects_pushed_out"] = pushed;
    v["objects"] = objects;
    v["objects_removed"] = removed;
    v["plan_ms_median"] = num(quantile(plan_ms, 0.5));
    v["plan_ms_p90"] = num(quantile(plan_ms, 0.9));
    v["vgn_success"] = num(attempts > 0 ? static_cast<double>(successes) / static_cast<double>(attempts) : std::nan(""));
    v["vgn_percent_cleared"] = num(objects > 0 ? static_cast<double>(removed) / static_cast<double>(objects) : std::nan(""));
    v["share_piles_ge9_removed"] = num(n_piles > 0 ? static_cast<double>(ge9) / n_piles : std::nan(""));
    v["stop_reasons"] = stop_reasons;
    v["faults"] = faults;
    json t1 = json::object(), t2d = json::object(), t2f = json::object();
    for (auto [k, c] : removed_hist) t1[std::to_string(k)] = c;
    for (auto [k, c] : doubles_hist) t2d[std::to_string(k)] = c;
    for (auto [k, c] : failed_hist) t2f[std::to_string(k)] = c;
    v["table1_objects_removed_per_pile"] = t1;
    v["table2_double_grasps_per_pile"] = t2d;
    v["table2_failed_grasps_per_pile"] = t2f;
    v["box_success_per_pile"] = box_json(box_stats(success_per_pile));
    v["box_attempts_to_clear"] = box_json(box_stats(attempts_to_clear));
    out["variants"][name] = v;
  }

  // Paired comparisons on the same piles.
  std::mt19937_64 rng(bootstrap_seed);
  json paired = json::object();
  auto per_pile = [&](const std::string& name, auto metric) {
    std::vector<double> v;
    for (const auto& [k, pp] : by_variant[name]) v.push_back(metric(*pp));
    return v;
  };
  auto success = [](const json& p) {
    const double d = p["attempts"].get<double>() + p["left"].get<double>();
    return d > 0 ? p["successes"].get<double>() / d : 0.0;
  };
  auto cleared_m = [](const json& p) { return p["cleared"].get<bool>() ? 1.0 : 0.0; };
  auto attempts_m = [](const json& p) { return p["attempts"].get<double>() / std::max(1.0, p["objects"].get<double>()); };
  auto removed_m = [](const json& p) { return p["removed"].get<double>(); };
  for (std::size_t i = 0; i < order.size(); ++i) {
    for (std::size_t j = i + 1; j < order.size(); ++j) {
      // Pair by pile index: only piles both variants ran.
      std::vector<int> common;
      for (const auto& [k, pp] : by_variant[order[i]])
        if (by_variant[order[j]].count(k)) common.push_back(k);
      auto pick = [&](const std::string& name, auto metric) {
        std::vector<double> v;
        for (int k : common) v.push_back(metric(*by_variant[name][k]));
        return v;
      };
      json pj;
      pj["grasp_success"] = paired_diff(pick(order[i], success), pick(order[j], success), rng, bootstrap_samples);
      pj["piles_cleared"] = paired_diff(pick(order[i], cleared_m), pick(order[j], cleared_m), rng, bootstrap_samples);
      pj["attempts_per_object"] = paired_diff(pick(order[i], attempts_m), pick(order[j], attempts_m), rng, bootstrap_samples);
      pj["objects_removed"] = paired_diff(pick(order[i], removed_m), pick(order[j], removed_m), rng, bootstrap_samples);
      paired[order[i] + "_vs_" + order[j]] = pj;
    }
  }
  (void)per_pile;
  out["paired"] = paired;
  out["bootstrap"] = {{"seed", bootstrap_seed}, {"samples", bootstrap_samples}};
  out["paper_real_robot"] = {{"grasp_success", 0.752}, {"piles_cleared", 0.78}, {"attempts_per_object", 1.21}};
  return out;
}

namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

std::string fmt(const json& v, int digits = 3, bool percent = false) {
  if (v.is_null()) return "&ndash;";
  if (v.is_number()) {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(percent ? 1 : digits);
    o << (percent ? v.get<double>() * 100.0 : v.get<double>()) << (percent ? " %" : "");
    return o.str();
  }
  return esc(v.dump());
}

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) | static_cast<unsigned char>(in[i + 2]);
    out += t[(v >> 18) & 63]; out += t[(v >> 12) & 63]; out += t[(v >> 6) & 63]; out += t[v & 63];
  }
  if (i + 1 == in.size()) {
    const unsigned v = static_cast<unsigned char>(in[i]) << 16;
    out += t[(v >> 18) & 63]; out += t[(v >> 12) & 63]; out += "==";
  } else if (i + 2 == in.size()) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8);
    out += t[(v >> 18) & 63]; out += t[(v >> 12) & 63]; out += t[(v >> 6) & 63]; out += '=';
  }
  return out;
}

// A horizontal SVG box plot, one row per variant.
std::string box_svg(const json& summary, const std::string& key, const std::string& title, double lo, double hi) {
  const auto& order = summary["variant_order"];
  const int row = 34, left = 190, width = 460;
  const int height = 40 + row * static_cast<int>(order.size());
  auto x = [&](double v) { return left + (hi > lo ? (v - lo) / (hi - lo) : 0.5) * width; };
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << left + width + 30 << "' height='" << height << "'>";
  s << "<text x='4' y='16' font-weight='bold'>" << esc(title) << "</text>";
  for (int k = 0; k <= 4; ++k) {
    const double v = lo + (hi - lo) * k / 4.0;
    s << "<line x1='" << x(v) << "' y1='24' x2='" << x(v) << "' y2='" << height - 12 << "' stroke='#ddd'/>";
    s << "<text x='" << x(v) - 10 << "' y='" << height - 1 << "' font-size='11'>" << fmt(v, 2) << "</text>";
  }
  int r = 0;
  for (const auto& nm : order) {
    const json& b = summary["variants"][nm.get<std::string>()][key];
    const int y = 30 + row * r++;
    s << "<text x='4' y='" << y + 16 << "' font-size='12'>" << esc(nm.get<std::string>()) << "</text>";
    if (b["n"].get<int>() == 0) continue;
    const double q1 = b["q1"], q3 = b["q3"], med = b["median"], wl = b["whisker_low"], wh = b["whisker_high"];
    s << "<line x1='" << x(wl) << "' y1='" << y + 11 << "' x2='" << x(wh) << "' y2='" << y + 11 << "' stroke='black'/>";
    s << "<rect x='" << x(q1) << "' y='" << y << "' width='" << std::max(1.0, x(q3) - x(q1)) << "' height='22' fill='#9ecae1' stroke='black'/>";
    s << "<line x1='" << x(med) << "' y1='" << y << "' x2='" << x(med) << "' y2='" << y + 22 << "' stroke='#d62728' stroke-width='2'/>";
    for (const auto& o : b["outliers"]) s << "<circle cx='" << x(o.get<double>()) << "' cy='" << y + 11 << "' r='3' fill='none' stroke='black'/>";
  }
  s << "</svg>";
  return s.str();
}

}  // namespace

std::string render_report(const json& summary, const std::vector<std::string>& overlay_pngs) {
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset='utf-8'><title>pilegrasp benchmark</title><style>"
       "body{font-family:sans-serif;margin:24px;color:#222;background:#fff}table{border-collapse:collapse;margin:12px 0}"
       "td,th{border:1px solid #999;padding:4px 8px;text-align:right}th{background:#eee}td:first-child{text-align:left}"
       "img{max-width:420px;margin:4px;border:1px solid #ccc}</style></head><body>";
  h << "<h1>pilegrasp benchmark (paper &sect;5 protocol, simulated cell)</h1>";
  const auto& order = summary["variant_order"];
  h << "<h2>Summary</h2><table id='summary'><tr><th>variant</th><th>piles</th><th>grasp success (mean per pile)</th>"
       "<th>pooled</th><th>piles cleared</th><th>attempts / object</th><th>failed</th><th>double</th><th>ghost attempts</th>"
       "<th>pushed out</th><th>VGN success</th><th>VGN % cleared</th><th>&ge; 9 removed</th><th>plan ms (median)</th></tr>";
  for (const auto& nm : order) {
    const json& v = summary["variants"][nm.get<std::string>()];
    h << "<tr><td>" << esc(nm.get<std::string>()) << "</td><td>" << v["piles"] << "</td><td>" << fmt(v["grasp_success"], 3, true)
      << "</td><td>" << fmt(v["grasp_success_pooled"], 3, true) << "</td><td>" << fmt(v["piles_cleared"], 3, true) << "</td><td>"
      << fmt(v["attempts_per_object"]) << "</td><td>" << v["failed_grasps"] << "</td><td>" << v["double_grasps"] << "</td><td>"
      << v["ghost_attempts"] << "</td><td>" << v["objects_pushed_out"] << "</td><td>" << fmt(v["vgn_success"], 3, true)
      << "</td><td>" << fmt(v["vgn_percent_cleared"], 3, true) << "</td><td>" << fmt(v["share_piles_ge9_removed"], 3, true)
      << "</td><td>" << fmt(v["plan_ms_median"], 2) << "</td></tr>";
  }
  h << "<tr><td>paper (real robot)</td><td>50</td><td>75.2 %</td><td></td><td>78.0 %</td><td>1.210</td><td colspan='8'></td></tr></table>";

  // Table 1: objects removed per pile; Table 2: double / failed grasps per pile.
  auto hist_table = [&](const std::string& key, const std::string& title, int max_k) {
    h << "<h2>" << esc(title) << "</h2><table><tr><th>variant</th>";
    for (int k = 0; k <= max_k; ++k) h << "<th>" << k << "</th>";
    h << "</tr>";
    for (const auto& nm : order) {
      const json& t = summary["variants"][nm.get<std::string>()][key];
      h << "<tr><td>" << esc(nm.get<std::string>()) << "</td>";
      for (int k = 0; k <= max_k; ++k) h << "<td>" << t.value(std::to_string(k), 0) << "</td>";
      h << "</tr>";
    }
    h << "</table>";
  };
  hist_table("table1_objects_removed_per_pile", "Table 1: piles by number of objects removed", 11);
  hist_table("table2_double_grasps_per_pile", "Table 2a: piles by number of double grasps", 5);
  hist_table("table2_failed_grasps_per_pile", "Table 2b: piles by number of failed grasps", 5);

  h << "<h2>Failure attribution</h2><table><tr><th>variant</th><th>stop reasons</th><th>failed on ghost objects</th>"
       "<th>failed on real objects (contour / grasp error)</th></tr>";
  for (const auto& nm : order) {
    const json& v = summary["variants"][nm.get<std::string>()];
    h << "<tr><td>" << esc(nm.get<std::string>()) << "</td><td>" << esc(v["stop_reasons"].dump()) << "</td><td>"
      << v["failures_on_ghosts"] << "</td><td>" << v["failures_on_real_objects"] << "</td></tr>";
  }
  h << "</table>";

  h << "<h2>Figure 12: grasp success per pile</h2>" << box_svg(summary, "box_success_per_pile", "success per pile (whiskers 1.5 IQR)", 0.0, 1.0);
  double max_att = 12;
  for (const auto& nm : order) max_att = std::max(max_att, summary["variants"][nm.get<std::string>()]["box_attempts_to_clear"].value("whisker_high", 0.0) + 1);
  h << "<h2>Figure 13: attempts to clear a pile</h2>" << box_svg(summary, "box_attempts_to_clear", "attempts per cleared pile (whiskers 1.5 IQR)", 0.0, max_att);

  h << "<h2>Paired differences (same piles)</h2><table><tr><th>comparison</th><th>metric</th><th>diff</th><th>95 % CI</th><th>n</th></tr>";
  for (const auto& [pair, metrics] : summary["paired"].items()) {
    for (const auto& [m, d] : metrics.items())
      h << "<tr><td>" << esc(pair) << "</td><td>" << esc(m) << "</td><td>" << fmt(d["diff"]) << "</td><td>[" << fmt(d["ci_low"]) << ", "
        << fmt(d["ci_high"]) << "]</td><td>" << d["n"] << "</td></tr>";
  }
  h << "</table>";
  if (!overlay_pngs.empty()) {
    h << "<h2>Sample attempts</h2><div>";
    for (const auto& path : overlay_pngs) {
      std::ifstream f(path, std::ios::binary);
      std::stringstream ss;
      ss << f.rdbuf();
      h << "<img alt='" << esc(path) << "' src='data:image/png;base64," << base64(ss.str()) << "'>";
    }
    h << "</div>";
  }
  h << "</body></html>\n";
  return h.str();
}

}  // namespace pilegrasp::app
