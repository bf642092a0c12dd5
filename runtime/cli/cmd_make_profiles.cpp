// `slamadapt make-profiles SOURCE -o DIR`: from a plain recording to a profile file a run can use,
// without motion capture: a reference run (the pipeline's defaults at every frame, or --reference
// FILE), the DSE over the joint space (profiles/shipped/spaces/joint.yaml unless --space), and the
// front with its run:, camera and divergence sections (DIR/front.yaml). Resumable: run it again
// with the same DIR and it reuses the reference and the samples already measured.
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "dse_args.hpp"
#include "number_option.hpp"
#include "slamadapt/profiles/profile_loader.hpp"

namespace slamadapt::cli {
namespace {

namespace fs = std::filesystem;

std::string default_space() {
  for (const fs::path& dir : profiles::shipped_profile_dirs()) {
    const fs::path space = dir / "spaces" / "joint.yaml";
    if (fs::is_regular_file(space)) return space.string();
  }
  throw std::invalid_argument("make-profiles: no shipped spaces/joint.yaml found; give --space");
}

}  // namespace

void add_make_profiles_command(CLI::App& app) {
  auto a = std::make_shared<DseArgs>();
  a->budget = 24;
  a->sampler = "refine";
  a->workers = 2;
  a->reference = "auto";
  CLI::App* cmd = app.add_subcommand(
      "make-profiles",
      "From a recording to a profile file, without motion capture: a reference run, the DSE over "
      "SLAM parameters x keep fractions, the front with its run: and camera sections");
  cmd->add_option("source", a->source, "the recording: a TUM-layout folder (tum:PATH, icl:PATH)")
      ->required();
  cmd->add_option("-o,--out", a->out, "output folder (front.yaml, samples.csv, report.md, plots)")
      ->required();
  cmd->add_option("--space", a->space, "parameter space YAML")->default_str("shipped spaces/joint.yaml");
  cmd->add_option("--reference", a->reference,
                  "auto (the pipeline's defaults at every frame, run first) or a TUM trajectory "
                  "FILE; 'none': the recording's own ground truth")
      ->capture_default_str();
  add_number(cmd, "--budget", a->budget, NumberRule::integer_from(1), "samples to measure");
  cmd->add_option("--sampler", a->sampler, "random or refine")->capture_default_str();
  add_number(cmd, "--workers", a->workers, NumberRule::integer_from(1),
             "parallel worker processes (1 with --in-process)");
  add_number(cmd, "--seed", a->seed, NumberRule::integer_from(0), "sampler seed");
  add_number(cmd, "--max-frames", a->max_frames, NumberRule::integer_from(0),
             "use the first N frames (0 = all)");
  cmd->add_option("--objectives", a->output.objectives, "objectives of the front")
      ->capture_default_str();
  cmd->add_flag("--in-process", a->in_process, "run samples in this process (no workers)");
  cmd->add_flag("--no-progress", a->no_progress, "no progress bar");
  add_time_budget(cmd, a->time_budget_s);
  cmd->callback([a, cmd] {
    DseArgs args = *a;
    if (args.in_process && cmd->count("--workers") == 0) args.workers = 1;  // one sample at a time
    if (args.space.empty()) args.space = default_space();
    if (args.reference == "none") args.reference.clear();
    run_dse_command(args);
  });
}

}  // namespace slamadapt::cli
