// `dse --reference auto|FILE`: each sample's error measured against a reference trajectory instead
// of motion capture. `auto` runs the pipeline's default configuration at every frame over the
// recording first (OUT/reference/: trajectory.txt, frames.csv, summary.json; reused when there),
// and the source's ground truth becomes that trajectory (source key groundtruth=FILE).
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "dse_args.hpp"
#include "slamadapt/runtime/core/run_request.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/report/run_report.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::cli {
namespace {

namespace fs = std::filesystem;

// The default configuration at every frame, offline; its trajectory file.
std::string run_reference(const DseArgs& a) {
  const fs::path dir = fs::path(a.out) / "reference";
  const fs::path trajectory = dir / "trajectory.txt";
  if (fs::exists(dir / "summary.json") && fs::exists(trajectory)) {
    std::fprintf(stderr, "dse: reference: reusing %s\n", trajectory.string().c_str());
    return trajectory.string();
  }
  runtime::SourceOptions so;
  so.load_colour = false;
  if (a.max_frames > 0) so.max_frames = a.max_frames;
  auto source = runtime::open_source(a.source, so);
  runtime::RunRequest request;
  request.gate = "every";
  request.switching = false;
  runtime::Runtime rt(runtime::resolve_run(request).options, slam::make_pipeline(a.output.pipeline),
                      {}, runtime::make_fixed_battery(1.0));
  runtime::RunReportOptions ro;
  ro.out_dir = dir.string();
  ro.source = a.source;
  ro.pipeline = a.output.pipeline;
  ro.profiles_from = "none (the reference: the pipeline's defaults at every frame)";
  ro.default_profile = true;
  ro.plot = false;
  ro.progress = false;
  ro.print_to = stderr;
  std::fprintf(stderr, "dse: reference: the pipeline's defaults at every frame over %s\n",
               a.source.c_str());
  runtime::RunReport report(rt, ro);
  (void)report.finish(rt.run_source(*source), source.get());
  return trajectory.string();
}

}  // namespace

std::string apply_reference(DseArgs& a) {
  if (a.reference.empty()) return "motion capture (the source's ground truth)";
  const std::string scheme = a.source.substr(0, a.source.find(':'));
  const bool folder = a.source.find(':') == std::string::npos;
  if (!folder && scheme != "tum" && scheme != "icl") {
    throw std::invalid_argument("--reference: needs a dataset folder source (tum:, icl: or a "
                                "plain folder), not '" + a.source + "'");
  }
  if (a.source.find("?groundtruth=") != std::string::npos ||
      a.source.find("&groundtruth=") != std::string::npos) {
    throw std::invalid_argument("--reference '" + a.reference + "' and the source's groundtruth= "
                                "both name the errors' reference; give one");
  }
  std::string file = a.reference;
  std::string said = "the trajectory " + fs::path(file).filename().string() + " (--reference FILE)";
  if (a.reference == "auto") {
    file = run_reference(a);
    said = "the pipeline's defaults at every frame (--reference auto; OUT/reference/)";
  } else if (!fs::is_regular_file(file)) {
    throw std::invalid_argument("--reference '" + file + "': no such file (a TUM trajectory)");
  }
  a.source += (a.source.find('?') == std::string::npos ? "?" : "&") +
              std::string("groundtruth=") + fs::absolute(file).string();
  return said;
}

}  // namespace slamadapt::cli
