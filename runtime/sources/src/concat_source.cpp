// Playlist source: `concat:SRC1,SRC2,...` plays several sources back to back as one stream.
//
// Rules (docs/sources.md, "concat"):
//   - each part is a whole source string with its own keys (`tum:A?max_frames=100`); a comma ends
//     a part, so a part's path may not contain one;
//   - playback and speed belong to the whole stream (the command line's --realtime, or none): a
//     part that names `playback` or `speed` is refused, as is a nested `concat:`;
//   - time is continuous: a part whose first stamp is not at least one frame period (1 / the
//     previous part's nominal rate) after the previous part's last stamp is shifted by the
//     difference; a part that already follows (two stretches of one recording) is left as recorded;
//   - frame indices count the whole stream; skipped frames pass through with the part named;
//   - every part must have the same image size; ground truth is kept as each part records it (one
//     world only when the parts come from one recording, as ../shared/data's two fr1_rpy folders);
//   - max_frames (the stream's) bounds the whole stream.
#include <sstream>

#include "source_factories.hpp"

namespace slamadapt::runtime {
namespace {

struct Part {
  std::string uri;
  std::unique_ptr<FrameSource> source;
};

class ConcatSource final : public FrameSource {
 public:
  ConcatSource(std::string uri, std::vector<Part> parts, std::optional<std::int64_t> max_frames)
      : parts_(std::move(parts)), max_frames_(max_frames) {
    const SourceInfo& first = parts_.front().source->info();
    info_ = first;
    info_.uri = std::move(uri);
    info_.warnings.clear();
    info_.inputs.clear();
    std::int64_t count = 0;
    bool count_known = true;
    std::ostringstream d;
    d << "concat of " << parts_.size() << " sources:";
    for (const Part& p : parts_) {
      const SourceInfo& i = p.source->info();
      if (i.width != first.width || i.height != first.height) {
        throw SourceError("source '" + info_.uri + "': part '" + p.uri + "' makes " +
                          std::to_string(i.width) + "x" + std::to_string(i.height) +
                          " frames, the first part " + std::to_string(first.width) + "x" +
                          std::to_string(first.height) + " (every part must have one image size)");
      }
      info_.has_ground_truth = info_.has_ground_truth && i.has_ground_truth;
      if (i.frame_count) count += *i.frame_count;
      else count_known = false;
      for (const std::string& w : i.warnings) info_.warnings.push_back(p.uri + ": " + w);
      info_.inputs.insert(info_.inputs.end(), i.inputs.begin(), i.inputs.end());
      d << " [" << i.description << "]";
    }
    info_.frame_count = count_known ? std::optional<std::int64_t>(count) : std::nullopt;
    if (info_.frame_count && max_frames_) info_.frame_count = std::min(*info_.frame_count, *max_frames_);
    info_.description = d.str();
  }

  const SourceInfo& info() const override { return info_; }

  SourceCounters counters() const override {
    SourceCounters c;
    for (const Part& p : parts_) {
      const SourceCounters pc = p.source->counters();
      c.skipped += pc.skipped;
      c.untaken += pc.untaken;
      c.gaps_skipped += pc.gaps_skipped;
    }
    c.delivered = delivered_;
    return c;
  }

  /// Ends a wait of the part being played (every part: the caller may race with a part change).
  void interrupt() override {
    for (Part& p : parts_) p.source->interrupt();
  }

  PullResult next(Frame& frame) override {
    while (current_ < parts_.size()) {
      if (max_frames_ && delivered_ >= *max_frames_) return {PullStatus::kEnd, {}};
      Part& part = parts_[current_];
      PullResult r = part.source->next(frame);
      if (r.status == PullStatus::kEnd) {
        period_s_ = 1.0 / part.source->info().nominal_rate_hz;
        ++current_;
        part_started_ = false;
        continue;
      }
      if (r.status != PullStatus::kFrame) {
        r.reason = part.uri + ": " + r.reason;
        return r;
      }
      if (!part_started_) {
        part_started_ = true;
        const double earliest = last_t_s_ + period_s_;
        offset_s_ = (delivered_ > 0 && frame.t_s < earliest) ? earliest - frame.t_s : 0.0;
      }
      frame.t_s += offset_s_;
      frame.index = delivered_++;
      last_t_s_ = frame.t_s;
      return r;
    }
    return {PullStatus::kEnd, {}};
  }

 private:
  std::vector<Part> parts_;
  std::optional<std::int64_t> max_frames_;
  SourceInfo info_;
  std::size_t current_ = 0;
  bool part_started_ = false;
  double offset_s_ = 0.0;   ///< added to the current part's stamps
  double last_t_s_ = 0.0;   ///< stamp of the last delivered frame (after the offset)
  double period_s_ = 0.0;   ///< nominal frame period of the part that ended last
  std::int64_t delivered_ = 0;
};

}  // namespace

namespace detail {

std::unique_ptr<FrameSource> open_concat(const std::string& uri, const std::string& list,
                                         const SourceOptions& options) {
  std::vector<Part> parts;
  SourceOptions part_options = options;
  part_options.playback = PlaybackMode::kAsFastAsConsumed;  // the whole stream is paced, once
  part_options.max_frames.reset();                           // the whole stream is bounded, once
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    std::string part = list.substr(start, comma - start);
    start = comma + 1;
    if (part.empty()) {
      throw SourceError("source '" + uri + "': empty part (expected concat:SRC1,SRC2,...)");
    }
    const std::string query = part.find('?') == std::string::npos ? "" : part.substr(part.find('?'));
    if (part.rfind("concat:", 0) == 0) {
      throw SourceError("source '" + uri + "': part '" + part + "' is itself a concat (list its parts instead)");
    }
    for (const char* key : {"playback=", "speed="}) {
      if (query.find(std::string("?") + key) != std::string::npos ||
          query.find(std::string("&") + key) != std::string::npos) {
        throw SourceError("source '" + uri + "': part '" + part + "' sets '" +
                          std::string(key, std::string(key).size() - 1) +
                          "'; pacing belongs to the whole stream (e.g. slamadapt run --realtime)");
      }
    }
    parts.push_back({part, open_source(part, part_options)});
  }
  if (parts.size() < 2) {
    throw SourceError("source '" + uri + "': expected at least two parts, concat:SRC1,SRC2[,...]");
  }
  return std::make_unique<ConcatSource>(uri, std::move(parts), options.max_frames);
}

}  // namespace detail
}  // namespace slamadapt::runtime
