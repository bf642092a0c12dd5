// Wrapping an RGB-D stream from your own capture callback with the runtime (the drone-computer case).
//
// Your camera driver calls you with raw buffers (here: 8-bit grey and 16-bit depth in millimetres,
// as many drivers deliver them). In the callback you fill a slamadapt Frame and push() it: push never
// waits for SLAM, and it hands back an older frame's buffers, so refilling the same Frame object
// allocates nothing once the runtime's pool has cycled. The runtime gates frames by divergence and
// battery, runs SLAM on its own thread, and tells an observer what it decided.
//
//   example_wrap_capture_callback [SOURCE] [SECONDS]
// SOURCE defaults to synthetic:drone (any source string; it stands in for the camera here).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "slamadapt/profiles/profile_loader.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/factory.hpp"

namespace {

/// Stand-in for a vendor SDK: calls `on_frame` from its own thread with raw buffers.
class FakeCameraDriver {
 public:
  using Callback = std::function<void(double t_s, const std::uint8_t* grey, const std::uint16_t* depth_mm,
                                      int width, int height)>;
  FakeCameraDriver(const std::string& source, double seconds)
      : source_(slamadapt::runtime::open_source(
            source, [] {
              slamadapt::runtime::SourceOptions o;
              o.playback = slamadapt::runtime::PlaybackMode::kRealTime;  // frames come at 30 Hz
              o.load_colour = false;
              return o;
            }())),
        seconds_(seconds) {}
  const slamadapt::runtime::SourceInfo& info() const { return source_->info(); }

  void run(const Callback& on_frame) {
    slamadapt::Frame f;
    std::vector<std::uint16_t> depth_mm;
    double t0 = -1.0;
    while (source_->next(f).status == slamadapt::runtime::PullStatus::kFrame) {
      if (t0 < 0) t0 = f.t_s;
      if (f.t_s - t0 > seconds_) break;
      depth_mm.resize(f.depth_m.size());
      for (std::size_t i = 0; i < depth_mm.size(); ++i) {
        depth_mm[i] = static_cast<std::uint16_t>(f.depth_m.pixels[i] * 1000.0f + 0.5f);
      }
      on_frame(f.t_s, f.intensity.data(), depth_mm.data(), f.width(), f.height());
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
  const double seconds = argc > 2 ? std::atof(argv[2]) : 5.0;
  try {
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

    // 3. Your capture callback: fill one reused Frame, push it, return at once.
    slamadapt::Frame frame;
    std::int64_t index = 0;
    camera.run([&](double t_s, const std::uint8_t* grey, const std::uint16_t* depth_mm, int w, int h) {
      frame.t_s = t_s;
      frame.index = index++;
      frame.intrinsics = intrinsics;
      frame.intensity.resize(w, h);  // no allocation once the buffers have cycled
      frame.depth_m.resize(w, h);
      std::copy(grey, grey + std::size_t(w) * std::size_t(h), frame.intensity.data());
      for (std::size_t i = 0; i < frame.depth_m.size(); ++i) frame.depth_m.pixels[i] = depth_mm[i] * 1e-3f;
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
