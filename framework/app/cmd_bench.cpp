// `pilegrasp bench`: the paper's §5 protocol (a new random pile per trial, run to exhaustion)
// for every variant of the config on the same seeded piles; and `pilegrasp bench-merge`.
#include "bench_metrics.hpp"
#include "command.hpp"
#include "run_output.hpp"

#include <pilegrasp/host.hpp>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace pilegrasp::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const bool kSectionsRegistered = [] {
  register_config_section("bench", {
      ParamBuilder("piles").integer(50).range(1, 100000).unit("1").doc("number of random piles per variant"),
      ParamBuilder("seed").integer(1).range(0, 1e15).unit("1").doc("base seed; pile k's seed depends on it and k only"),
      ParamBuilder("bootstrap_samples").integer(2000).range(100, 1000000).unit("1").doc("resamples for paired confidence intervals"),
      ParamBuilder("overlays_per_variant").integer(2).range(0, 100).unit("1").doc("attempt overlays of pile 0 kept for the report"),
  });
  register_override_map_section("bench", "variants");
  return true;
}();

/// Seed of pile k: independent of variant, shard and job count.
std::uint64_t pile_seed(std::uint64_t base, int k) {
  std::uint64_t z = base * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(k) + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return (z ^ (z >> 31)) & 0x7FFFFFFFFFFFULL;  // fits YAML/JSON integers exactly
}

struct Variant {
  std::string name;
  std::vector<std::string> overrides;
  std::unique_ptr<Host> host;
};

json pile_record(const std::string& variant, int k, std::uint64_t seed, const RunSummary& s,
                 const std::vector<AttemptRecord>& attempts, double wall_s, const std::optional<GroundTruth>& truth_end) {
  json rec;
  int successes = 0, failed = 0, doubles = 0, ghosts = 0, ghost_fail = 0, contour_fail = 0, pushed = 0;
  json plan_ms = json::array(), detail = json::array();
  for (const auto& a : attempts) {
    successes += a.outcome == AttemptOutcome::Success;
    failed += a.outcome == AttemptOutcome::None;
    doubles += a.outcome == AttemptOutcome::Double;
    ghosts += !a.target_truth_id.has_value();
    ghost_fail += !a.target_truth_id && a.outcome == AttemptOutcome::None;
    contour_fail += a.target_truth_id && a.outcome == AttemptOutcome::None;
    pushed += static_cast<int>(a.pushed_out.size());
    plan_ms.push_back(a.plan_ms);
    detail.push_back({{"target_truth_id", a.target_truth_id ? json(*a.target_truth_id) : json(nullptr)},
                      {"lifted_ids", a.lifted_ids},
                      {"outcome", to_string(a.outcome)},
                      {"index_value", number_or_null(a.grasp.index.value)},
                      {"width", a.grasp.grasp.width_m},
                      {"fallback_segmentation", a.fallback_segmentation},
                      {"descent_stop_above_m", number_or_null(a.descent_stop_above_m)},
                      {"closed_width_m", number_or_null(a.closed_width_m)},
                      {"message", a.message}});
  }
  int left = std::max(0, s.objects - s.removed);
  if (truth_end) left = static_cast<int>(truth_end->objects_in_workspace.size() + truth_end->objects_out_of_workspace.size());
  rec = {{"variant", variant}, {"pile", k}, {"seed", seed}, {"objects", s.objects}, {"removed", s.removed},
         {"attempts", s.attempts}, {"successes", successes}, {"failed", failed}, {"doubles", doubles},
         {"ghost_attempts", ghosts}, {"ghost_failures", ghost_fail}, {"contour_failures", contour_fail},
         {"pushed_out", pushed}, {"left", left}, {"cleared", s.cleared}, {"stop_reason", to_string(s.stop_reason)},
         {"stop_message", s.stop_message}, {"grasp_success", s.grasp_success}, {"plan_ms", plan_ms}, {"wall_s", wall_s}, {"attempt_outcomes", detail}};
  return rec;
}

std::vector<json> read_jsonl(const fs::path& path) {
  std::vector<json> out;
  std::ifstream f(path);
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    if (line.empty()) continue;
    try {
      out.push_back(json::parse(line));
    } catch (const std::exception& e) {
      // A line cut by an interrupted run is dropped (that pile reruns), anything else is an error.
      if (f.peek() == EOF) {
        spdlog::warn("{}:{}: incomplete last line ignored", path.string(), n);
        continue;
      }
      throw InputError(path.string() + ":" + std::to_string(n) + ": not a JSON line: " + e.what());
    }
  }
  return out;
}

/// Sorted by (variant order, pile), one record per (variant, pile).
std::vector<json> normalise(std::vector<json> piles, const std::vector<std::string>& order) {
  std::map<std::pair<std::size_t, int>, json> m;
  for (auto& p : piles) {
    const std::string v = p["variant"];
    auto it = std::find(order.begin(), order.end(), v);
    const std::size_t rank = it == order.end() ? order.size() : static_cast<std::size_t>(it - order.begin());
    const int pile_index = p["pile"].get<int>();  // before the move below
    m[{rank, pile_index}] = std::move(p);
  }
  std::vector<json> out;
  for (auto& [k, v] : m) out.push_back(std::move(v));
  return out;
}

void write_outputs(const fs::path& dir, const std::vector<json>& piles, const std::vector<std::string>& order, std::uint64_t seed,
                   int bootstrap) {
  std::ostringstream lines;
  for (const auto& p : piles) lines << p.dump() << "\n";
  write_atomically(dir / "piles.jsonl", lines.str());
  json summary = summarize(piles, order, seed, bootstrap);
  write_atomically(dir / "summary.json", summary.dump(2));
  std::vector<std::string> overlays;
  if (fs::is_directory(dir / "overlays"))
    for (const auto& e : fs::directory_iterator(dir / "overlays"))
      if (e.path().extension() == ".png") overlays.push_back(e.path().string());
  std::sort(overlays.begin(), overlays.end());
  write_atomically(dir / "report.html", render_report(summary, overlays));
}

struct BenchOptions {
  std::string config;
  int piles = 0;
  long long seed = -1;
  std::string out;
  int jobs = 1;
  std::string shard = "0/1";
  std::string objects;
  std::string variants;
  std::vector<std::string> sets;
};

std::pair<int, int> parse_shard(const std::string& s) {
  const auto slash = s.find('/');
  try {
    if (slash != std::string::npos) {
      const int i = std::stoi(s.substr(0, slash)), n = std::stoi(s.substr(slash + 1));
      if (n >= 1 && i >= 0 && i < n) return {i, n};
    }
  } catch (...) {
  }
  throw InputError("--shard " + s + ": expected i/N with 0 <= i < N");
}

int bench_command(const BenchOptions& opt, const GlobalOptions& g) {
  const auto [shard_i, shard_n] = parse_shard(opt.shard);
  std::vector<std::string> base_sets = opt.sets;
  if (!opt.objects.empty()) base_sets.push_back("devices.cell.params.objects=" + opt.objects);
  Host base = load_host(opt.config, base_sets, g.plugin_paths);
  const Parameters& bench = base.config.sections.at("bench");
  const int n_piles = opt.piles > 0 ? opt.piles : static_cast<int>(bench.get_int("piles"));
  const std::uint64_t seed = opt.seed >= 0 ? static_cast<std::uint64_t>(opt.seed) : static_cast<std::uint64_t>(bench.get_int("seed"));
  const int bootstrap = static_cast<int>(bench.get_int("bootstrap_samples"));
  const int overlays_per_variant = static_cast<int>(bench.get_int("overlays_per_variant"));

  std::vector<Variant> variants;
  const auto vm = base.config.override_maps.find("bench.variants");
  if (vm == base.config.override_maps.end() || vm->second.empty()) variants.push_back({"default", {}, nullptr});
  else
    for (const auto& [name, ov] : vm->second) variants.push_back({name, ov, nullptr});
  if (!opt.variants.empty()) {
    std::set<std::string> wanted;
    std::stringstream ss(opt.variants);
    for (std::string v; std::getline(ss, v, ',');) wanted.insert(v);
    for (const auto& w : wanted)
      if (std::none_of(variants.begin(), variants.end(), [&](auto& v) { return v.name == w; }))
        throw InputError("--variants: no variant named '" + w + "' in " + opt.config);
    variants.erase(std::remove_if(variants.begin(), variants.end(), [&](auto& v) { return !wanted.count(v.name); }), variants.end());
  }
  std::vector<std::string> order;
  for (auto& v : variants) {
    std::vector<std::string> sets = v.overrides;
    sets.insert(sets.end(), base_sets.begin(), base_sets.end());
    try {
      v.host = std::make_unique<Host>(load_host(opt.config, sets, g.plugin_paths));
    } catch (const ConfigError& e) {
      throw ConfigError(e.where(), std::string("variant '") + v.name + "': " +
                                       (e.where().empty() ? e.what() : std::string(e.what()).substr(e.where().size() + 2)));
    }
    if (!v.host->config.gripper) throw ConfigError(opt.config, "bench needs a `gripper:` description");
    order.push_back(v.name);
  }

  const fs::path dir = opt.out;
  fs::create_directories(dir / "overlays");
  std::vector<json> done = fs::exists(dir / "piles.jsonl") ? read_jsonl(dir / "piles.jsonl") : std::vector<json>{};
  std::set<std::pair<std::string, int>> have;
  for (const auto& p : done) have.insert({p["variant"].get<std::string>(), p["pile"].get<int>()});

  struct Task { std::size_t variant; int pile; };
  std::vector<Task> tasks;
  for (int k = 0; k < n_piles; ++k) {
    if (k % shard_n != shard_i) continue;
    for (std::size_t v = 0; v < variants.size(); ++v)
      if (!have.count({variants[v].name, k})) tasks.push_back({v, k});
  }
  spdlog::info("bench: {} variants x {} piles (shard {}/{}), {} to run, {} already in {}", variants.size(), n_piles, shard_i, shard_n,
               tasks.size(), have.size(), dir.string());

  std::mutex mu;
  std::ofstream jsonl(dir / "piles.jsonl", std::ios::app);
  std::atomic<std::size_t> next{0}, finished{0};
  std::atomic<bool> failed{false};
  std::string failure;
  const auto t0 = std::chrono::steady_clock::now();
  auto progress = [&] {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::size_t f = finished, n = tasks.size();
    const double eta = f > 0 ? el / static_cast<double>(f) * static_cast<double>(n - f) : 0.0;
    const int width = 30;
    const int filled = n ? static_cast<int>(width * f / n) : width;
    std::fprintf(stderr, "\r[%s%s] %zu/%zu piles, %.0f s elapsed, ETA %.0f s   ", std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), f, n, el, eta);
    std::fflush(stderr);
  };
  auto worker = [&] {
    for (;;) {
      const std::size_t t = next++;
      if (t >= tasks.size() || failed) return;
      const Task task = tasks[t];
      const Variant& v = variants[task.variant];
      const std::uint64_t s = pile_seed(seed, task.pile);
      try {
        const auto ts = std::chrono::steady_clock::now();
        Pipeline pipeline = build_pipeline(*v.host, s);
        Devices devices = build_devices(*v.host, s);
        if (Status st = devices.cell->reset(s); !st) throw std::runtime_error("cell reset: " + st.message);
        if (Status st = devices.gripper->activate(); !st) throw std::runtime_error("gripper: " + st.message);
        PickLoop loop(pipeline, devices, *v.host->config.gripper, v.host->config.loop);
        RunObserver obs;
        if (task.pile == 0 && overlays_per_variant > 0) {
          obs.on_attempt = [&](const AttemptRecord& a, const PlanResult& plan) {
            if (a.number > overlays_per_variant || !plan.scene.frame) return;
            char name[160];
            std::snprintf(name, sizeof name, "%s_pile0_attempt%02d.png", v.name.c_str(), a.number);
            write_overlay(dir / "overlays" / name, plan, *plan.scene.frame, &a);
          };
        }
        RunSummary summary = loop.run(obs);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
        json rec = pile_record(v.name, task.pile, s, summary, loop.attempts(), wall, devices.cell->ground_truth());
        std::lock_guard<std::mutex> lock(mu);
        jsonl << rec.dump() << "\n";
        jsonl.flush();
        done.push_back(std::move(rec));
        ++finished;
        progress();
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        failed = true;
        failure = "variant '" + v.name + "' pile " + std::to_string(task.pile) + ": " + e.what();
      }
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < std::max(1, opt.jobs); ++j) threads.emplace_back(worker);
  for (auto& th : threads) th.join();
  std::fprintf(stderr, "\n");
  jsonl.close();
  auto piles = normalise(std::move(done), order);
  write_outputs(dir, piles, order, seed, bootstrap);
  json summary = json::parse(std::ifstream(dir / "summary.json"));
  for (const auto& name : order) {
    const auto& v = summary["variants"][name];
    std::cout << name << ": piles " << v["piles"] << ", grasp success " << v["grasp_success"] << ", piles cleared "
              << v["piles_cleared"] << ", attempts/object " << v["attempts_per_object"] << "\n";
  }
  if (failed) {
    std::cerr << "error: " << failure << " (finished piles are kept; rerun to resume)\n";
    return 1;
  }
  return 0;
}

int merge_command(const std::string& out, const std::vector<std::string>& shards) {
  std::vector<json> piles;
  std::vector<std::string> order;
  std::uint64_t seed = 1;
  int bootstrap = 2000;
  const fs::path dir = out;
  fs::create_directories(dir / "overlays");
  for (const auto& s : shards) {
    const fs::path sd = s;
    if (!fs::exists(sd / "piles.jsonl")) throw InputError(s + ": no piles.jsonl (not a bench output folder)");
    for (auto& p : read_jsonl(sd / "piles.jsonl")) piles.push_back(std::move(p));
    if (fs::exists(sd / "summary.json")) {
      json sum = json::parse(std::ifstream(sd / "summary.json"));
      if (sum.contains("bootstrap")) {
        seed = sum["bootstrap"]["seed"].get<std::uint64_t>();
        bootstrap = sum["bootstrap"]["samples"].get<int>();
      }
      for (const auto& v : sum["variant_order"])
        if (std::find(order.begin(), order.end(), v.get<std::string>()) == order.end()) order.push_back(v);
    }
    if (fs::is_directory(sd / "overlays"))
      for (const auto& e : fs::directory_iterator(sd / "overlays"))
        fs::copy_file(e.path(), dir / "overlays" / e.path().filename(), fs::copy_options::overwrite_existing);
  }
  for (const auto& p : piles)
    if (std::find(order.begin(), order.end(), p["variant"].get<std::string>()) == order.end()) order.push_back(p["variant"]);
  auto sorted = normalise(std::move(piles), order);
  write_outputs(dir, sorted, order, seed, bootstrap);
  std::cout << "merged " << sorted.size() << " pile records from " << shards.size() << " folders into " << out << "\n";
  return 0;
}

void setup_bench(CLI::App& root, GlobalOptions& g, std::function<void(int)> set_exit) {
  auto* cmd = root.add_subcommand("bench", "run the paper's 50-pile protocol for every variant on the same seeded piles");
  auto opt = std::make_shared<BenchOptions>();
  cmd->add_option("--config", opt->config, "bench config (with a bench: section)")->required();
  cmd->add_option("--piles", opt->piles, "piles per variant (default: bench.piles)");
  cmd->add_option("--seed", opt->seed, "base seed (default: bench.seed)");
  cmd->add_option("--out", opt->out, "output folder (resumable)")->required();
  cmd->add_option("--jobs", opt->jobs, "parallel workers")->check(CLI::Range(1, 256));
  cmd->add_option("--shard", opt->shard, "i/N: run the piles k with k mod N = i");
  cmd->add_option("--objects", opt->objects, "object set for the cell (paper11, random:N, folder)");
  cmd->add_option("--variants", opt->variants, "comma-separated subset of the config's variants");
  cmd->add_option("--set", opt->sets, "override KEY.PATH=YAML_VALUE for every variant (repeatable)");
  cmd->callback([opt, &g, set_exit] { set_exit(bench_command(*opt, g)); });

  auto* merge = root.add_subcommand("bench-merge", "merge shard folders of `bench --shard` into one result");
  auto out = std::make_shared<std::string>();
  auto shards = std::make_shared<std::vector<std::string>>();
  merge->add_option("--out", *out, "merged output folder")->required();
  merge->add_option("shards", *shards, "shard output folders")->required();
  merge->callback([out, shards, set_exit] { set_exit(merge_command(*out, *shards)); });
}

}  // namespace

PILEGRASP_REGISTER_COMMAND(bench, setup_bench);

}  // namespace pilegrasp::app
