// `slamadapt eval`: ATE and RPE of an estimated trajectory against ground truth, exactly as TUM's
// evaluate_ate.py and evaluate_rpe.py (--fixed_delta --delta N --delta_unit f) compute them.
//
//   slamadapt eval --gt groundtruth.txt --est estimate.txt [--json] [--max-diff 0.02]
//                  [--rpe-delta 1] [--offset 0] [-o FILE]
// Both files are TUM trajectories (`timestamp tx ty tz qx qy qz qw`). A malformed line is an error
// naming the file and line. See docs/metrics.md.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "number_option.hpp"
#include "slamadapt/base/output_file.hpp"
#include "slamadapt/base/path_guard.hpp"
#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/trajectory.hpp"

namespace slamadapt::cli {
namespace {

struct EvalArgs {
  std::string gt_path;
  std::string est_path;
  bool json = false;
  double max_diff_s = 0.02;
  int rpe_delta_frames = 1;
  double offset_s = 0.0;
  std::string output;
};

nlohmann::json stats_json(const slam::ErrorStats& s) {
  return {{"count", s.count}, {"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median},
          {"std", s.std},     {"min", s.min},   {"max", s.max}};
}

void print_stats(std::ostream& out, const char* label, const slam::ErrorStats& s,
                 const char* unit) {
  std::string line;  // any length: errors of 1e300 m have 300 digits
  append_format(line,
                         "  %-14s rmse %.6f  mean %.6f  median %.6f  std %.6f  min %.6f  max %.6f %s\n",
                         label, s.rmse, s.mean, s.median, s.std, s.min, s.max, unit);
  out << line;
}

/// The report to stdout or to `path`, every write and the close checked.
void write_report(const std::string& path, const std::string& text) {
  if (path.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    finish_stream(stdout, "stdout", false);
    return;
  }
  OutputFile file(path);
  file.append(text);
  if (!file.close()) throw std::runtime_error("--output: " + file.error());
}

void run_eval(const EvalArgs& args) {
  if (!args.output.empty()) {
    if (std::string why = output_overlaps_input(args.output, {args.gt_path, args.est_path});
        !why.empty()) {
      throw std::invalid_argument("eval: " + why);
    }
  }
  const slam::Trajectory gt = slam::read_tum_trajectory(args.gt_path);
  const slam::Trajectory est = slam::read_tum_trajectory(args.est_path);

  slam::AteOptions ate_options;
  ate_options.association.max_difference_s = args.max_diff_s;
  ate_options.association.offset_s = args.offset_s;
  slam::RpeOptions rpe_options;
  rpe_options.delta_frames = args.rpe_delta_frames;
  rpe_options.offset_s = args.offset_s;

  const slam::AteResult ate = slam::compute_ate(gt, est, ate_options);
  const slam::RpeResult rpe = slam::compute_rpe(gt, est, rpe_options);

  std::ostringstream out;
  if (args.json) {
    const Eigen::Quaterniond q(ate.T_gt_est.linear());
    const Eigen::Vector3d t = ate.T_gt_est.translation();
    nlohmann::json j = {
        {"ground_truth", args.gt_path},
        {"estimate", args.est_path},
        {"max_difference_s", args.max_diff_s},
        {"offset_s", args.offset_s},
        {"ate",
         {{"pairs", ate.translation_m.count},
          {"translation_m", stats_json(ate.translation_m)},
          {"alignment_T_gt_est",
           {{"t", {t.x(), t.y(), t.z()}}, {"q_xyzw", {q.x(), q.y(), q.z(), q.w()}}}}}},
        {"rpe",
         {{"delta_frames", args.rpe_delta_frames},
          {"pairs", rpe.translation_m.count},
          {"translation_m", stats_json(rpe.translation_m)},
          {"rotation_deg", stats_json(rpe.rotation_deg)}}},
    };
    out << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  } else {
    out << "ground truth: " << args.gt_path << " (" << gt.size() << " poses)\n"
        << "estimate:     " << args.est_path << " (" << est.size() << " poses)\n"
        << "ATE (evaluate_ate.py, max difference " << args.max_diff_s << " s, rigid alignment): "
        << ate.translation_m.count << " pairs\n";
    print_stats(out, "translation", ate.translation_m, "m");
    out << "RPE (evaluate_rpe.py --fixed_delta --delta " << args.rpe_delta_frames
        << " --delta_unit f): " << rpe.translation_m.count << " pairs\n";
    print_stats(out, "translation", rpe.translation_m, "m");
    print_stats(out, "rotation", rpe.rotation_deg, "deg");
  }
  write_report(args.output, out.str());
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "ATE and RPE of an estimated TUM trajectory against ground truth (as TUM's tools)");
  cmd->add_option("--gt", args->gt_path, "ground-truth trajectory (TUM format)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--est", args->est_path, "estimated trajectory (TUM format)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", args->json, "print JSON instead of text");
  add_number(cmd, "--max-diff", args->max_diff_s, NumberRule::in(1e-6, 3600.0),
             "largest timestamp difference of an association, seconds");
  add_number(cmd, "--rpe-delta", args->rpe_delta_frames, NumberRule::integer_in(1, 1000000),
             "RPE over this many estimate frames");
  add_number(cmd, "--offset", args->offset_s, NumberRule::any(),
             "time offset added to the estimate's stamps, seconds");
  cmd->add_option("-o,--out,--output", args->output,
                  "write the report to this file instead of stdout (--output: old spelling)")
      ->default_str("stdout");
  cmd->callback([args] { run_eval(*args); });
}

}  // namespace slamadapt::cli
