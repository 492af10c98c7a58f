// `pilegrasp eval-segmentation --labels labels.png (--truth S.pcd | --truth-mask M.png) [--json]`:
// object precision / recall / F1 of a one-to-one matching at IoU >= 0.5 against the PCD's OSD
// labels (0 invalid and ignored, 1-9 table, 10 k + j part j of object k), over- and
// under-segmentation counts; with --truth-mask, the foreground IoU against a binary mask.
#include "command.hpp"
#include "frame_io.hpp"
#include "segmentation_metrics.hpp"

#include <pilegrasp/status.hpp>

#include <nlohmann/json.hpp>

#include <iomanip>
#include <iostream>

namespace pilegrasp::app {
namespace {

struct EvalOptions {
  std::string labels, truth, truth_mask;
  double iou = 0.5;
  bool json = false;
};

int run_eval(const EvalOptions& opt) {
  if (opt.truth.empty() == opt.truth_mask.empty()) throw InputError("eval-segmentation: give exactly one of --truth or --truth-mask");
  int w = 0, h = 0;
  const auto labels16 = read_label_png(opt.labels, w, h);
  const std::vector<std::uint32_t> predicted(labels16.begin(), labels16.end());
  nlohmann::json out = {{"labels", opt.labels}};
  if (!opt.truth.empty()) {
    const PcdFrame pcd = load_pcd(opt.truth);
    if (pcd.labels.empty()) throw InputError(opt.truth + ": the PCD has no label field");
    if (pcd.frame.width() != w || pcd.frame.height() != h)
      throw InputError(opt.labels + ": " + std::to_string(w) + "x" + std::to_string(h) + " but the truth is " +
                       std::to_string(pcd.frame.width()) + "x" + std::to_string(pcd.frame.height()));
    std::vector<std::uint32_t> truth;
    std::vector<std::uint8_t> ignore;
    osd_truth(pcd.labels, truth, ignore);
    const auto s = score_segmentation(predicted, truth, ignore, opt.iou);
    out["truth"] = opt.truth;
    out["iou_threshold"] = opt.iou;
    out["true_objects"] = s.true_objects;
    out["predicted_objects"] = s.predicted_objects;
    out["matched"] = s.matched;
    out["precision"] = s.precision;
    out["recall"] = s.recall;
    out["f1"] = s.f1;
    out["mean_matched_iou"] = s.mean_matched_iou;
    out["over_segmented"] = s.over_segmented;
    out["under_segmented"] = s.under_segmented;
    if (!opt.json)
      std::cout << std::fixed << std::setprecision(3) << "true objects " << s.true_objects << ", predicted " << s.predicted_objects
                << ", matched " << s.matched << " (IoU >= " << opt.iou << ")\nprecision " << s.precision << "  recall " << s.recall
                << "  F1 " << s.f1 << "  mean matched IoU " << s.mean_matched_iou << "\nover-segmented " << s.over_segmented
                << "  under-segmented " << s.under_segmented << "\n";
  } else {
    int mw = 0, mh = 0;
    const auto mask16 = read_label_png(opt.truth_mask, mw, mh);
    if (mw != w || mh != h) throw InputError(opt.truth_mask + ": size differs from " + opt.labels);
    const std::vector<std::uint32_t> mask(mask16.begin(), mask16.end());
    const double iou = foreground_iou(predicted, mask);
    out["truth_mask"] = opt.truth_mask;
    out["foreground_iou"] = iou;
    if (!opt.json) std::cout << std::fixed << std::setprecision(3) << "foreground IoU " << iou << "\n";
  }
  if (opt.json) std::cout << out.dump(2) << "\n";
  return 0;
}

void setup_eval(CLI::App& root, GlobalOptions&, std::function<void(int)> set_exit) {
  auto opt = std::make_shared<EvalOptions>();
  auto* cmd = root.add_subcommand("eval-segmentation", "score a label image against ground truth");
  cmd->add_option("--labels", opt->labels, "labels.png written by `pilegrasp segment`")->required();
  cmd->add_option("--truth", opt->truth, "PCD with an OSD/mOSD label field");
  cmd->add_option("--truth-mask", opt->truth_mask, "binary foreground mask (PNG)");
  cmd->add_option("--iou", opt->iou, "IoU for a match")->check(CLI::Range(0.01, 1.0));
  cmd->add_flag("--json", opt->json, "machine-readable output");
  cmd->callback([opt, set_exit] { set_exit(run_eval(*opt)); });
}

}  // namespace

PILEGRASP_REGISTER_COMMAND(eval_segmentation, setup_eval);

}  // namespace pilegrasp::app
