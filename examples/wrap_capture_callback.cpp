// Wrapping an RGB-D stream from your own capture callback with the runtime (the drone-computer case).
//
// Your camera driver calls you with OpenCV images (here: a BGR colour image and 16-bit depth in
// millimetres, as RealSense and most OpenCV-based drivers deliver them). In the callback you turn
// them into a slamadapt Frame with frame_from_mat and push() it: push never waits for SLAM, and it
// hands back an older frame's buffers, so refilling the same Frame object allocates nothing once the
// runtime's pool has cycled. The runtime gates frames by divergence and battery, runs SLAM on its
// own thread, and tells an observer what it decided.
//
//   example_wrap_capture_callback [SOURCE] [SECONDS]
// SOURCE defaults to synthetic:drone (any source string; it stands in for the camera here).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "slamadapt/profiles/profile_loader.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/opencv_frame.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/base/parse_number.hpp"

namespace {

/// Stand-in for a vendor SDK: calls `on_frame` from its own thread with OpenCV images.
class FakeCameraDriver {
 public:
  using Callback = std::function<void(double t_s, const cv::Mat& bgr, const cv::Mat& depth_mm)>;
  FakeCameraDriver(const std::string& source, double seconds)
      : source_(slamadapt::runtime::open_source(
            source, [] {
              slamadapt::runtime::SourceOptions o;
              o.playback = slamadapt::runtime::PlaybackMode::kRealTime;  // frames come at 30 Hz
              return o;
            }())),
        seconds_(seconds) {}
  const slamadapt::runtime::SourceInfo& info() const { return source_->info(); }

  void run(const Callback& on_frame) {
    slamadapt::Frame f;
    cv::Mat bgr, depth_mm;
    double t0 = -1.0;
    while (source_->next(f).status == slamadapt::runtime::PullStatus::kFrame) {
      if (t0 < 0) t0 = f.t_s;
      if (f.t_s - t0 > seconds_) break;
      if (f.colour.empty()) {
        cv::cvtColor(cv::Mat(f.height(), f.width(), CV_8UC1, f.intensity.data()), bgr,
                     cv::COLOR_GRAY2BGR);
      } else {
        cv::cvtColor(cv::Mat(f.height(), f.width(), CV_8UC3, f.colour.data()), bgr,
                     cv::COLOR_RGB2BGR);
      }
      cv::Mat(f.height(), f.width(), CV_32FC1, f.depth_m.data()).convertTo(depth_mm, CV_16U, 1000.0);
      on_frame(f.t_s, bgr, depth_mm);
    }
  }

 private:
  std::unique_ptr<slamadapt::runtime::FrameSource> source_;
  double seconds_;
};

}  // namespace

int main(int argc, char** argv) {
  namespace rt = slamadapt::runtime;
  const std::string source = argc > 1 ? argv[1] : "synthetic:drone";
  try {
    const double seconds =
        argc > 2 ? slamadapt::parse_number(argv[2], "SECONDS", slamadapt::NumberRule::positive()) : 5.0;
    FakeCameraDriver camera(source, seconds);
    const slamadapt::Intrinsics intrinsics = camera.info().intrinsics;

    // 1. The runtime: live queues (drop oldest), the built-in SLAM with the shipped profiles that
    //    suit the source (or your own file: load_profiles("my_front.yaml", ...)), a simulated
    //    battery at 60 %.
    rt::RuntimeOptions options;
    options.block_when_full = false;
    slamadapt::policies::SimulatedBatteryOptions battery;
    battery.initial_state_of_charge = 0.6;
    options.energy_model = battery;
    auto pipeline = slamadapt::slam::make_pipeline("kinfu");
    const auto loaded = slamadapt::profiles::load_profiles(
        "", {pipeline->name(), pipeline->describe_params()}, source);
    std::printf("profiles: %s\n", loaded.from.c_str());
    rt::Runtime runtime(options, std::move(pipeline), loaded.profiles,
                        rt::make_simulated_battery(battery));

    // 2. Observe it (called on the runtime's notifier thread, never on the frame path).
    auto observer = std::make_shared<rt::CallbackObserver>();
    std::atomic<int> kept{0}, dropped{0};
    observer->decision = [&](const rt::FrameDecision& d) { (d.kept ? kept : dropped).fetch_add(1); };
    observer->event = [](const rt::AdaptationEvent& e) {
      std::printf("event %s: %s\n", std::string(rt::to_string(e.kind)).c_str(), e.reason.c_str());
    };
    observer->pose = [](const rt::FramePose& p) {
      if (p.index % 30 == 0) {
        const auto t = p.T_world_cam.translation();
        std::printf("pose of frame %lld: (%.3f, %.3f, %.3f) m, SLAM %.1f ms\n", (long long)p.index,
                    t.x(), t.y(), t.z(), p.slam_ms);
      }
    };
    runtime.add_observer(observer);
    runtime.start();

    // 3. Your capture callback: fill one reused Frame from the OpenCV images, push it, return.
    slamadapt::Frame frame;
    std::int64_t index = 0;
    rt::MatFrameOptions mat_options;
    mat_options.depth_scale = 1000.0;  // millimetres
    mat_options.keep_colour = false;   // the runtime and the built-in SLAM use intensity and depth
    camera.run([&](double t_s, const cv::Mat& bgr, const cv::Mat& depth_mm) {
      rt::frame_from_mat(bgr, depth_mm, intrinsics, t_s, mat_options, frame);
      frame.index = index++;
      frame.T_world_cam_gt.reset();  // a real camera has no ground truth
      (void)runtime.push(std::move(frame));
    });

    // 4. Stop: drains the queues, joins the threads, returns the summary.
    const rt::RunSummary s = runtime.stop();
    std::printf("%llu frames in, %llu kept, %llu processed; gate work p99 %.3f ms; SLAM %.1f ms/frame;"
                " energy %.1f J\n",
                (unsigned long long)s.counters.frames_in, (unsigned long long)s.counters.kept_by_gate,
                (unsigned long long)s.counters.processed, s.gate_work_ms.p99_ms, s.slam_ms.mean_ms,
                s.energy_used_j);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_wrap_capture_callback: %s\n", e.what());
    return 1;
  }
}
