// `slamadapt run`'s arguments: a runtime::RunRequest (what the library takes) and what only the
// program decides (where frames come from, where outputs go, DDS). run_options.cpp maps the flags
// onto it; cmd_run.cpp runs it through the same library calls an embedding program makes.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dds_options.hpp"
#include "slamadapt/runtime/core/run_request.hpp"
#include "slamadapt/slam/factory.hpp"

namespace slamadapt::cli {

struct RunArgs {
  runtime::RunRequest request;
  std::string source;    ///< empty: the demo (run_demo.hpp)
  std::string profiles;  ///< empty: the shipped files; "none": no profiles
  std::string pipeline = std::string(slam::kDefaultPipeline);
  std::string battery;   ///< empty: "sim", or the demo's battery without --source
  double speed = 1.0;
  std::string out;
  std::string map_ply;
  std::int64_t max_frames = 0;  ///< 0: all
  std::vector<std::string> set;
  std::optional<int> threads;  ///< --threads: SLAM worker threads for every profile (set threads=N)
  bool quiet = false;
  bool no_plot = false;
  DdsCliOptions dds;             ///< --dds, --domain, --ns, --dds-config, --dds-security
  bool dds_commands = false;     ///< --dds-commands: take commands from DDS (opt-in)
  bool dds_no_commands = false;  ///< old spelling of the default (commands refused)
  std::string map_frame = "map", camera_frame = "camera";
};

/// Adds every `run` flag to `cmd`, each filling `args` (which must outlive the parse).
void add_run_options(CLI::App* cmd, RunArgs& args);

}  // namespace slamadapt::cli
