// `slamadapt record SOURCE OUT_DIR|-o OUT_DIR [--frames N] [--overwrite]`: saves any source as a TUM RGB-D
// folder (rgb/, depth/ 16-bit PNG x5000, rgb.txt, depth.txt, groundtruth.txt), readable back with
// `tum:OUT_DIR` and by TUM's and evo's tools. See docs/sources.md.
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "number_option.hpp"
#include "slamadapt/base/path_guard.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/runtime/sources/tum_writer.hpp"
#include "stop_signals.hpp"

namespace slamadapt::cli {

void add_record_command(CLI::App& app) {
  struct Args {
    std::string source;
    std::string out_dir;
    std::optional<long long> frames;  ///< unset: the whole source
    bool overwrite = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "record", "Save a source (synthetic scene, dataset, camera) as a TUM RGB-D folder");
  cmd->add_option("source", args->source,
                  "Source string, e.g. synthetic:drone?seed=2, tum:PATH, openni2: (see docs/sources.md)")
      ->required();
  cmd->add_option("out_dir,-o,--out", args->out_dir, "Folder to write (created)")->required();
  add_number(cmd, "--frames", args->frames, NumberRule::integer_from(0), "Stop after N frames")
      ->default_str("the whole source");
  cmd->add_flag("--overwrite", args->overwrite, "Write into a folder that already holds rgb.txt");
  cmd->callback([args] {
    auto source = runtime::open_source(args->source);
    if (std::string why = output_overlaps_input(args->out_dir, source->info().inputs);
        !why.empty()) {
      throw std::invalid_argument("record: " + why);
    }
    for (const std::string& warning : source->info().warnings) {
      std::fprintf(stderr, "slamadapt record: warning: %s\n", warning.c_str());
    }
    const StopSignals stop;  // Ctrl-C / SIGTERM: a whole sequence of what was recorded
    const runtime::RecordResult result = runtime::record_to_tum(
        *source, args->out_dir, args->frames.value_or(-1), args->overwrite, &stop.flag());
    std::printf("%s\nwrote %lld frames to %s%s",
                source->info().description.c_str(),
                static_cast<long long>(result.frames_written),
                args->out_dir.c_str(),
                result.interrupted ? " (stopped by a signal)" : "");
    if (result.frames_skipped > 0) {
      std::printf(", skipped %lld bad frames (last: %s)", static_cast<long long>(result.frames_skipped),
                  result.last_skip_reason.c_str());
    }
    std::printf("\n");
    if (result.source_failed) throw std::runtime_error("source failed: " + result.failure);
    if (result.frames_written == 0 && result.frames_skipped > 0) {
      throw std::runtime_error(
          "no usable frame: all " + std::to_string(result.frames_skipped) +
          " frames of the source were skipped; the last: " + result.last_skip_reason);
    }
  });
}

}  // namespace slamadapt::cli
