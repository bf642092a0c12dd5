// README "Use it as a library", whole: a camera callback wrapped, a profile file loaded and applied
// as `slamadapt run` applies it, DDS attached, the same outputs as `run -o` written.
//
//   example_use_as_library PROFILES OUT_DIR [DOMAIN]
// The camera is a stand-in (synthetic:alternating played at 30 Hz on its own thread). DDS goes to
// DOMAIN (default 0) with the Cyclone configuration of CYCLONEDDS_URI.
#include <cstdio>
#include <functional>
#include <memory>
#include <string>

#include "slamadapt/profiles/profile_loader.hpp"
#include "slamadapt/runtime/core/run_request.hpp"
#include "slamadapt/runtime/dds/dds_runtime.hpp"
#include "slamadapt/runtime/report/run_report.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/factory.hpp"

namespace {

/// Stand-in for a camera driver: calls back with each frame, at the camera's rate.
class Camera {
 public:
  explicit Camera(const std::string& uri)
      : source_(slamadapt::runtime::open_source(uri, [] {
          slamadapt::runtime::SourceOptions o;
          o.playback = slamadapt::runtime::PlaybackMode::kRealTime;
          return o;
        }())) {}
  void on_frame(std::function<void(slamadapt::Frame&)> callback) { callback_ = std::move(callback); }
  void run() {
    slamadapt::Frame frame;
    while (source_->next(frame).status == slamadapt::runtime::PullStatus::kFrame) callback_(frame);
  }

 private:
  std::unique_ptr<slamadapt::runtime::FrameSource> source_;
  std::function<void(slamadapt::Frame&)> callback_;
};

}  // namespace

int main(int argc, char** argv) try {
  if (argc < 3) {
    std::fprintf(stderr, "usage: example_use_as_library PROFILES OUT_DIR [DOMAIN]\n");
    return 2;
  }
  const std::string profile_file = argv[1], out_dir = argv[2];
  const int domain = argc > 3 ? std::stoi(argv[3]) : 0;
  Camera camera("synthetic:alternating?frames=120");
  // README begin
  namespace rt = slamadapt::runtime;
  auto slam = slamadapt::slam::make_pipeline("kinfu");
  auto loaded = slamadapt::profiles::load_profiles(profile_file, {slam->name(), slam->describe_params()});
  rt::RunRequest request;  // the flags of `slamadapt run`: unset ones are the file's, else defaults
  request.realtime = true;  // a live camera: the queues drop their oldest frame, push never waits
  const rt::ResolvedRun run = rt::resolve_run(request, loaded);  // refuses bounds it cannot honour
  rt::Runtime runtime(run.options, std::move(slam), loaded.profiles,
                      rt::make_battery_reader(request.battery));
  rt::DdsBridgeOptions dds_options;  // state, events, decisions, pose, odom, tf; commands off
  dds_options.dds.domain_id = domain;
  rt::DdsAttachment dds(runtime, std::make_shared<rt::DdsBridge>(dds_options));
  rt::RunReportOptions report_options;  // the files of `slamadapt run -o`
  report_options.out_dir = out_dir;        // trajectory, frames.csv, events.jsonl, summary, plot
  report_options.source = "camera";
  report_options.profiles_from = loaded.from;
  rt::RunReport report(runtime, report_options);
  runtime.start();
  camera.on_frame([&](slamadapt::Frame& frame) { runtime.push(std::move(frame)); });
  camera.run();  // your driver's loop; push() hands back an older frame's buffers to refill
  dds.stop();
  report.finish(runtime.stop());  // summary.json, plot.png and the printed summary
  // README end
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "example_use_as_library: %s\n", e.what());
  return 1;
}
