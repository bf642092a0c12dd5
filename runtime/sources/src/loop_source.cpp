// Looping source: `loop:SRC` reads SRC's frames into memory once, then plays them forward and
// back (0, 1, ..., K-1, K-2, ..., 1, 0, 1, ...) without end, so the motion stays continuous and a
// frame costs a copy, not a render or a PNG decode. It is what a soak needs: a source that can run
// for hours at several times the SLAM rate on a loaded machine (scripts/soak.sh).
//
// Rules (docs/sources.md, "loop"):
//   - SRC is one whole source string with its own keys; bound its length with its own max_frames
//     (`loop:tum:A?max_frames=120`); it must give 2 .. kMaxLoopFrames usable frames (skipped frames
//     are left out of the loop);
//   - playback and speed belong to the stream (the command line's --realtime): SRC is read as
//     fast as it gives frames, and SRC may not name `playback` or `speed`;
//   - stamps are SRC's first stamp plus n / SRC's nominal rate; indices count the stream; ground
//     truth is the cached frame's (the pose of the frame shown);
//   - the stream's max_frames bounds it; without one it never ends (frame_count unknown).
#include "source_factories.hpp"

namespace slamadapt::runtime {
namespace {

/// At most this many frames are cached (640x480 with colour: about 2.4 MB each).
constexpr std::int64_t kMaxLoopFrames = 1024;

class LoopSource final : public FrameSource {
 public:
  LoopSource(std::string uri, const std::string& part_uri, std::vector<Frame> frames,
             const SourceInfo& part_info, std::optional<std::int64_t> max_frames)
      : frames_(std::move(frames)), max_frames_(max_frames) {
    info_ = part_info;
    info_.uri = std::move(uri);
    info_.frame_count = max_frames_;
    info_.description = "loop of " + std::to_string(frames_.size()) + " frames, forward and back, of [" +
                        part_info.description + "] (" + part_uri + ")";
    period_s_ = 1.0 / part_info.nominal_rate_hz;
    t0_s_ = frames_.front().t_s;
  }

  const SourceInfo& info() const override { return info_; }
  SourceCounters counters() const override { return counters_; }

  PullResult next(Frame& frame) override {
    if (max_frames_ && counters_.delivered >= *max_frames_) return {PullStatus::kEnd, {}};
    const std::int64_t k = std::int64_t(frames_.size());
    const std::int64_t n = counters_.delivered;
    const std::int64_t phase = n % (2 * k - 2);
    frame = frames_[std::size_t(phase < k ? phase : 2 * k - 2 - phase)];  // reuses frame's buffers
    frame.t_s = t0_s_ + double(n) * period_s_;
    frame.index = n;
    ++counters_.delivered;
    return {PullStatus::kFrame, {}};
  }

 private:
  std::vector<Frame> frames_;
  std::optional<std::int64_t> max_frames_;
  SourceInfo info_;
  SourceCounters counters_;
  double period_s_ = 0.0;
  double t0_s_ = 0.0;
};

}  // namespace

namespace detail {

std::unique_ptr<FrameSource> open_loop(const std::string& uri, const std::string& part,
                                       const SourceOptions& options) {
  if (part.empty()) throw SourceError("source '" + uri + "': expected loop:SRC, e.g. loop:synthetic:handheld?frames=90");
  if (part.rfind("loop:", 0) == 0 || part.rfind("concat:", 0) == 0) {
    throw SourceError("source '" + uri + "': the looped part '" + part +
                      "' may not itself be a loop or a concat");
  }
  const std::string query = part.find('?') == std::string::npos ? "" : part.substr(part.find('?'));
  for (const char* key : {"playback=", "speed="}) {
    if (query.find(std::string("?") + key) != std::string::npos ||
        query.find(std::string("&") + key) != std::string::npos) {
      throw SourceError("source '" + uri + "': part '" + part + "' sets '" +
                        std::string(key, std::string(key).size() - 1) +
                        "'; pacing belongs to the whole stream (e.g. slamadapt run --realtime)");
    }
  }
  SourceOptions part_options = options;
  part_options.playback = PlaybackMode::kAsFastAsConsumed;
  part_options.max_frames.reset();
  std::unique_ptr<FrameSource> source = open_source(part, part_options);
  std::vector<Frame> frames;
  Frame frame;
  for (;;) {
    const PullResult r = source->next(frame);
    if (r.status == PullStatus::kEnd) break;
    if (r.status == PullStatus::kSkipped) continue;
    if (r.status == PullStatus::kFailed) throw SourceError("source '" + uri + "': " + part + ": " + r.reason);
    if (std::int64_t(frames.size()) == kMaxLoopFrames) {
      throw SourceError("source '" + uri + "': part '" + part + "' gives more than " +
                        std::to_string(kMaxLoopFrames) +
                        " frames, the most a loop caches; bound it with its own max_frames=N");
    }
    frames.push_back(frame);
  }
  if (frames.size() < 2) {
    throw SourceError("source '" + uri + "': part '" + part + "' gave " + std::to_string(frames.size()) +
                      " usable frame(s); a loop needs at least 2");
  }
  return std::make_unique<LoopSource>(uri, part, std::move(frames), source->info(), options.max_frames);
}

}  // namespace detail
}  // namespace slamadapt::runtime
