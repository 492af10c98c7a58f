#pragma once
// Metrics of the paper's §5 protocol computed from per-pile records (piles.jsonl), shared by
// `bench` and `bench-merge` so that merged shards give the same summary as one run.
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace pilegrasp::app {

/// Box-plot statistics with whiskers at 1.5 IQR (as the paper's Figs. 12-13).
struct BoxStats {
  double median = 0, q1 = 0, q3 = 0, whisker_low = 0, whisker_high = 0;
  std::vector<double> outliers;
  std::size_t n = 0;
};
BoxStats box_stats(std::vector<double> values);
double quantile(std::vector<double> sorted_values, double q);

/// summary.json from pile records (each a piles.jsonl object); variants in `order`.
nlohmann::json summarize(const std::vector<nlohmann::json>& piles, const std::vector<std::string>& order,
                         std::uint64_t bootstrap_seed, int bootstrap_samples);

/// Self-contained HTML report (tables, SVG box plots, embedded overlay PNGs).
std::string render_report(const nlohmann::json& summary, const std::vector<std::string>& overlay_pngs);

}  // namespace pilegrasp::app
