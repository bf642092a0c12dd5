// `slamadapt active-sim`: closed-loop active SLAM in the synthetic world (Algorithm 1 of Saeedi et
// al. 2017 against a random walk), over several seeds, with Table-II-style statistics.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "number_option.hpp"
#include "slamadapt/runtime/lab/active_compare.hpp"
#include "slamadapt/runtime/lab/active_sim.hpp"

namespace slamadapt::cli {
namespace {

struct ActiveArgs {
  const runtime::ActiveSimOptions defaults;
  std::string scene = "handheld";
  std::string planner = "active";
  std::string mode = "free";
  int steps = defaults.steps;
  int seeds = 1;
  int first_seed = 1;
  double rho = defaults.planner_options.rho_intensity;
  double lambda = defaults.planner_options.lambda;
  double ms_intensity = defaults.planner_options.ms_intensity;
  double ms_depth = defaults.planner_options.ms_depth;
  double min_valid = defaults.planner_options.min_valid_fraction;
  double t_step_m = defaults.planner_options.steps.translation_m;
  std::optional<double> r_step_deg;  ///< unset: the planner's step (0.0261799 rad = 1.5 deg)
  int width = defaults.width;
  int height = defaults.height;
  int downscale = defaults.prediction_downscale;
  std::string reference = "predicted";
  std::string cost = "flow";
  std::optional<double> ms_flow_px;  ///< unset: the planner's M_F
  std::string prediction = "warp";
  double actuation_sigma_m = defaults.actuation_sigma_m;
  double actuation_sigma_rad = defaults.actuation_sigma_rad;
  bool no_map_metrics = false;
  bool flow_of_parts = false;
  std::optional<int> panel_step;  ///< unset: the middle step
  std::optional<int> volume_resolution;  ///< unset: the pipeline's default
  std::optional<int> size_ratio;
  std::string out;
};

nlohmann::json stats(const std::vector<double>& v) {
  if (v.empty()) return nullptr;
  double mean = 0.0, mn = v[0], mx = v[0];
  for (double x : v) {
    mean += x;
    mn = std::min(mn, x);
    mx = std::max(mx, x);
  }
  mean /= double(v.size());
  double var = 0.0;
  for (double x : v) var += (x - mean) * (x - mean);
  const double sd = v.size() > 1 ? std::sqrt(var / double(v.size() - 1)) : 0.0;
  return {{"n", v.size()}, {"mean", mean}, {"std", sd}, {"min", mn}, {"max", mx}};
}

runtime::PlannerRuns run_planner(runtime::ActiveSimOptions o,
                                 const ActiveArgs& a,
                                 const std::string& out_dir);

void run(const ActiveArgs& a) {
  runtime::ActiveSimOptions o;
  const auto preset = runtime::parse_synthetic_preset(a.scene);
  if (!preset) throw std::invalid_argument("--scene '" + a.scene + "': not a synthetic preset");
  o.preset = *preset;
  const bool both = a.planner == "both";
  const auto planner = runtime::parse_planner_kind(both ? "active" : a.planner);
  if (!planner)
    throw std::invalid_argument("--planner '" + a.planner + "': use active, random or both");
  o.planner = *planner;
  const auto mode = runtime::parse_motion_mode(a.mode);
  if (!mode) throw std::invalid_argument("--mode '" + a.mode + "': use free or fixed-translation");
  o.mode = *mode;
  if (a.reference == "predicted") {
    o.reference = runtime::PredictionReference::kPredictedCurrent;
  } else if (a.reference == "frame") {
    o.reference = runtime::PredictionReference::kLastFrame;
  } else {
    throw std::invalid_argument("--reference '" + a.reference + "': use predicted or frame");
  }
  const auto cost = policies::parse_plan_cost(a.cost);
  if (!cost) throw std::invalid_argument("--cost '" + a.cost + "': use kl or flow");
  const auto prediction = runtime::parse_prediction_method(a.prediction);
  if (!prediction)
    throw std::invalid_argument("--prediction '" + a.prediction + "': use warp or raycast");
  o.prediction_method = *prediction;
  o.steps = a.steps;
  o.width = a.width;
  o.height = a.height;
  o.prediction_downscale = a.downscale;
  o.actuation_sigma_m = a.actuation_sigma_m;
  o.actuation_sigma_rad = a.actuation_sigma_rad;
  o.map_metrics = !a.no_map_metrics;
  o.flow_of_parts = a.flow_of_parts;
  if (a.volume_resolution) {
    o.pipeline_params["volume_resolution"] = std::int64_t{*a.volume_resolution};
  }
  if (a.size_ratio) o.pipeline_params["compute_size_ratio"] = std::int64_t{*a.size_ratio};
  auto& po = o.planner_options;
  po.cost_measure = *cost;
  po.rho_intensity = po.rho_depth = po.rho_flow = a.rho;
  if (a.ms_flow_px) po.ms_flow_px = *a.ms_flow_px;
  po.lambda = a.lambda;
  po.ms_intensity = a.ms_intensity;
  po.ms_depth = a.ms_depth;
  po.min_valid_fraction = a.min_valid;
  po.steps.translation_m = a.t_step_m;
  if (a.r_step_deg) po.steps.rotation_rad = *a.r_step_deg * M_PI / 180.0;
  o.validate();
  if (!both) {
    (void)run_planner(o, a, a.out);
    return;
  }
  // Both planners over the same seeds, then the paired table.
  o.planner = runtime::PlannerKind::kRandom;
  const runtime::PlannerRuns random = run_planner(o, a, a.out + "/random");
  o.planner = runtime::PlannerKind::kActive;
  const runtime::PlannerRuns active = run_planner(o, a, a.out + "/active");
  char title[256];
  std::snprintf(title,
                sizeof(title),
                "%s, %d steps, steps %g m / %g deg, %dx%d, cost %s, seeds %d-%d",
                a.mode.c_str(),
                o.steps,
                o.planner_options.steps.translation_m,
                o.planner_options.steps.rotation_rad * 180.0 / M_PI,
                o.width,
                o.height,
                a.cost.c_str(),
                a.first_seed,
                a.first_seed + a.seeds - 1);
  const std::string table = runtime::comparison_markdown(title, active, random);
  std::ofstream md(std::filesystem::path(a.out) / "compare.md");
  md << table;
  if (!md) throw std::runtime_error("cannot write compare.md in '" + a.out + "'");
  std::printf("%s", table.c_str());
}

// The per-seed figures of one planner that its summary.json condenses.
struct SeedSeries {
  std::vector<double> ate, rer, rcm, lost, path, plan_ms;
  int failures = 0;

  void add(const runtime::ActiveSimResult& r) {
    if (r.map_metrics) {
      rer.push_back(r.rer_mean_m);
      rcm.push_back(r.rcm);
    }
    ate.push_back(r.ate_rmse_m);
    lost.push_back(r.lost_frames);
    path.push_back(r.path_length_m);
    plan_ms.push_back(r.mean_plan_ms);
    failures += r.failed;
  }
};

// DIR/seed_<n>/{estimate.txt,groundtruth.txt,steps.csv} and, when the run drew it, DIR/panel.png.
void write_seed_files(const std::string& out_dir,
                      std::uint64_t seed,
                      const runtime::ActiveSimResult& r) {
  const std::filesystem::path dir =
      std::filesystem::path(out_dir) / ("seed_" + std::to_string(seed));
  std::filesystem::create_directories(dir);
  slam::write_tum_trajectory(
      (dir / "estimate.txt").string(), r.estimate, "slamadapt active-sim estimate");
  slam::write_tum_trajectory(
      (dir / "groundtruth.txt").string(), r.truth, "slamadapt active-sim true camera poses");
  runtime::write_active_steps_csv((dir / "steps.csv").string(), r);
  if (r.panel)
    runtime::write_prediction_panel((std::filesystem::path(out_dir) / "panel.png").string(),
                                    *r.panel);
}

// One seed's entry of summary.json's "runs".
nlohmann::json seed_json(std::uint64_t seed, const runtime::ActiveSimResult& r) {
  nlohmann::json j = {{"seed", seed},
                      {"ate_rmse_m", r.ate_rmse_m},
                      {"lost_frames", r.lost_frames},
                      {"degraded_frames", r.degraded_frames},
                      {"failed", r.failed},
                      {"blocked_motions", r.blocked_motions},
                      {"fallback_steps", r.fallback_steps},
                      {"path_length_m", r.path_length_m},
                      {"rotation_deg", r.rotation_deg},
                      {"mean_plan_ms", r.mean_plan_ms}};
  if (r.map_metrics) {
    j["rer_mean_m"] = r.rer_mean_m;
    j["rer_rmse_m"] = r.rer_rmse_m;
    j["rcm"] = r.rcm;
    j["map_points"] = r.map_points;
  }
  return j;
}

void add_to_rows(runtime::PlannerRuns& rows, const runtime::ActiveSimResult& r) {
  rows.ate_m.push_back(r.ate_rmse_m);
  rows.failed.push_back(r.failed);
  rows.path_m.push_back(r.path_length_m);
  rows.rotation_deg.push_back(r.rotation_deg);
  rows.plan_ms.push_back(r.mean_plan_ms);
}

nlohmann::json summary_json(const runtime::ActiveSimOptions& o,
                            const ActiveArgs& a,
                            const std::string& planner_name,
                            const SeedSeries& series,
                            const nlohmann::json& runs) {
  const auto& po = o.planner_options;
  return {{"scene", a.scene},
          {"planner", planner_name},
          {"mode", a.mode},
          {"steps", o.steps},
          {"seeds", a.seeds},
          {"first_seed", a.first_seed},
          {"rho", a.rho},
          {"lambda", a.lambda},
          {"ms_intensity", po.ms_intensity},
          {"ms_depth", po.ms_depth},
          {"min_valid_fraction", po.min_valid_fraction},
          {"translation_step_m", po.steps.translation_m},
          {"rotation_step_deg", po.steps.rotation_rad * 180.0 / M_PI},
          {"reference", a.reference},
          {"cost", a.cost},
          {"ms_flow_px", po.ms_flow_px},
          {"prediction", a.prediction},
          {"ate_rmse_m", stats(series.ate)},
          {"rer_mean_m", stats(series.rer)},
          {"rcm", stats(series.rcm)},
          {"lost_frames", stats(series.lost)},
          {"path_length_m", stats(series.path)},
          {"mean_plan_ms", stats(series.plan_ms)},
          {"failed_runs", series.failures},
          {"failure_rate", double(series.failures) / a.seeds},
          {"runs", runs}};
}

runtime::PlannerRuns run_planner(runtime::ActiveSimOptions o,
                                 const ActiveArgs& a,
                                 const std::string& out_dir) {
  const std::string planner_name(runtime::to_string(o.planner));
  runtime::PlannerRuns rows;
  rows.name = planner_name;
  std::filesystem::create_directories(out_dir);
  nlohmann::json runs = nlohmann::json::array();
  SeedSeries series;
  for (int s = 0; s < a.seeds; ++s) {
    o.seed = std::uint64_t(a.first_seed + s);
    o.panel_step = s == 0 ? a.panel_step.value_or(o.steps / 2) : -1;
    const runtime::ActiveSimResult r = runtime::run_active_sim(o);
    write_seed_files(out_dir, o.seed, r);
    runs.push_back(seed_json(o.seed, r));
    series.add(r);
    add_to_rows(rows, r);
    std::printf("seed %llu: ATE %.4f m, lost %d, path %.2f m, rot %.0f deg, RER %.4f m, RCM %.3f\n",
                static_cast<unsigned long long>(o.seed),
                r.ate_rmse_m,
                r.lost_frames,
                r.path_length_m,
                r.rotation_deg,
                r.rer_mean_m,
                r.rcm);
    std::fflush(stdout);
  }
  const nlohmann::json summary = summary_json(o, a, planner_name, series, runs);
  std::ofstream out(std::filesystem::path(out_dir) / "summary.json");
  out << summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  if (!out) throw std::runtime_error("cannot write summary.json in '" + out_dir + "'");
  std::printf("%s %s: ATE mean %.4f m (std %.4f), failure rate %d/%d\n",
              planner_name.c_str(),
              a.mode.c_str(),
              summary["ate_rmse_m"]["mean"].get<double>(),
              summary["ate_rmse_m"]["std"].get<double>(),
              series.failures,
              a.seeds);
  return rows;
}

}  // namespace

//   slamadapt active-sim --scene handheld --planner active|random --mode free|fixed-translation
//                        --steps 150 --seeds 10 --rho 0.5 --lambda 1 --out DIR
// Writes DIR/seed_<n>/{estimate.txt,groundtruth.txt,steps.csv}, DIR/panel.png (figure 7, first
// seed) and DIR/summary.json (per seed and mean/std/min/max of ATE, RER, RCM, failures).
// `--planner both` runs the random walk and then the active planner over the same seeds into
// DIR/random and DIR/active and writes DIR/compare.md (mean +/- std, failed runs, paired Wilcoxon
// signed-rank test). See docs/active-slam.md.
void add_active_sim_command(CLI::App& app) {
  auto args = std::make_shared<ActiveArgs>();
  CLI::App* c = app.add_subcommand(
      "active-sim", "closed-loop active SLAM in the synthetic world (Algorithm 1 vs random walk)");
  c->add_option("--scene", args->scene, "synthetic preset: handheld|drone|vacuum|alternating");
  c->add_option("--planner", args->planner,
                "active (Algorithm 1), random (random walk) or both (paired table)");
  c->add_option("--mode", args->mode, "free (49 motions) or fixed-translation (rotation only)");
  add_number(c, "--steps", args->steps, NumberRule::integer_from(2), "frames per run");
  add_number(c, "--seeds", args->seeds, NumberRule::integer_from(1),
             "runs, seeds first-seed .. first-seed + K - 1");
  add_number(c, "--first-seed", args->first_seed, NumberRule::integer_from(0), "first seed");
  add_number(c, "--rho", args->rho, NumberRule::non_negative(),
             "target fraction of the MS bound (rho_I = rho_D)");
  add_number(c, "--lambda", args->lambda, NumberRule::non_negative(), "weight of the depth term");
  add_number(c, "--ms-intensity", args->ms_intensity, NumberRule::positive(), "M_I (nats)");
  add_number(c, "--ms-depth", args->ms_depth, NumberRule::positive(), "M_D (nats)");
  add_number(c, "--min-valid", args->min_valid, NumberRule::in(0.0, 1.0),
             "exclude predictions with less valid map (fraction of the image)");
  c->add_option("--cost", args->cost, "planner cost: kl (histogram divergence) or flow");
  add_number(c, "--ms-flow", args->ms_flow_px, NumberRule::positive(), "M_F, camera pixels")
      ->default_str("the planner's");
  c->add_option("--prediction", args->prediction, "candidate views: warp (1 raycast) or raycast");
  add_number(c, "--t-step", args->t_step_m, NumberRule::positive(), "translation step (m)");
  add_number(c, "--r-step-deg", args->r_step_deg, NumberRule::positive(),
             "rotation step (degrees)")
      ->default_str("1.5");
  add_number(c, "--width", args->width, NumberRule::integer_from(8), "camera width");
  add_number(c, "--height", args->height, NumberRule::integer_from(8), "camera height");
  add_number(c, "--pred-downscale", args->downscale, NumberRule::integer_from(1),
             "predictions at camera size / this");
  c->add_option("--reference",
                args->reference,
                "divergence reference: predicted (map at current pose) or frame (last frame)");
  add_number(c, "--actuation-sigma-m", args->actuation_sigma_m, NumberRule::non_negative(),
             "actuation noise (m per axis)");
  add_number(c, "--actuation-sigma-rad", args->actuation_sigma_rad, NumberRule::non_negative(),
             "actuation noise (rad per axis)");
  c->add_flag("--no-map-metrics", args->no_map_metrics, "skip RER/RCM");
  c->add_flag("--flow-of-parts",
              args->flow_of_parts,
              "flow cost: rotation's + translation's flow (no cancellation)");
  add_number(c, "--panel-step", args->panel_step, NumberRule::integer_from(-1),
             "step of the figure-7 panel (-1: none)")
      ->default_str("the middle step");
  add_number(c, "--volume-resolution", args->volume_resolution, NumberRule::integer_from(1),
             "kinfu TSDF voxels per side")
      ->default_str("the pipeline's");
  add_number(c, "--size-ratio", args->size_ratio, NumberRule::integer_from(1),
             "kinfu compute_size_ratio")
      ->default_str("the pipeline's");
  c->add_option("-o,--out", args->out, "output directory")->required();
  c->callback([args] { run(*args); });
}

}  // namespace slamadapt::cli
