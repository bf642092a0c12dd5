// What `dse` (and make-profiles) learns of the recording before any sample runs: that it opens and
// has ground truth (ATE is always measured), its camera, and its difficulty in the bounds'
// measures, for the front's camera: and difficulty: sections.
#include <memory>
#include <optional>
#include <string>

#include "dse_args.hpp"
#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/runtime/core/run_request.hpp"
#include "slamadapt/runtime/lab/difficulty.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::cli {

using profiles::DseError;

std::string probe_recording(const std::string& source,
                            const std::string& intensity_measure,
                            std::optional<std::int64_t> max_frames,
                            OutputArgs& output) {
  const std::optional<runtime::Measure> measure = runtime::parse_measure(intensity_measure);
  if (!measure) {
    throw DseError("--bound-intensity '" + intensity_measure + "': not a divergence measure");
  }
  runtime::SourceOptions source_options;
  source_options.load_colour = false;
  std::unique_ptr<runtime::FrameSource> probe = runtime::open_source(source, source_options);
  slamadapt::Frame first;
  const runtime::PullResult pulled = probe->next(first);
  if (pulled.status != runtime::PullStatus::kFrame) {
    throw DseError(source + ": cannot read a first frame" +
                   (pulled.reason.empty() ? std::string() : ": " + pulled.reason));
  }
  if (!first.T_world_cam_gt) {
    throw DseError(source + ": the source has no ground truth, so ATE cannot be measured");
  }
  output.camera = runtime::camera_of(probe->info());
  const std::string description = probe->info().description;
  // One pass over the frames the samples use (a fresh source: the probe has read one).
  probe = runtime::open_source(source, source_options);
  output.difficulty = runtime::recording_difficulty(*probe, source, *measure, max_frames);
  return description;
}

}  // namespace slamadapt::cli
