// TUM-format folder writer.
#include "slamadapt/runtime/sources/tum_writer.hpp"

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "slamadapt/base/folder_lock.hpp"
#include "slamadapt/base/output_file.hpp"
#include "slamadapt/runtime/sources/interrupt_watcher.hpp"
#include "tum_format.hpp"

namespace slamadapt::runtime {

struct TumWriter::Impl {
  std::unique_ptr<FolderLock> lock;  ///< first: held until the lists are closed
  std::filesystem::path folder;
  std::unique_ptr<OutputFile> rgb_list, depth_list, gt_list;
  double last_t = -INFINITY;
  cv::Mat bgr, depth16;
  bool closed = false;
};

namespace {

std::unique_ptr<OutputFile> open_list(const std::filesystem::path& path, const char* header) {
  std::unique_ptr<OutputFile> out;
  try {
    out = std::make_unique<OutputFile>(path.string());
  } catch (const std::runtime_error& e) {
    throw SourceError(e.what());
  }
  out->append(header);
  if (!out->flush()) throw SourceError(out->error());
  return out;
}

}  // namespace

TumWriter::TumWriter(const std::filesystem::path& folder, bool overwrite) : impl_(std::make_unique<Impl>()) {
  impl_->folder = folder;
  try {
    impl_->lock = std::make_unique<FolderLock>(folder, "this recording");
  } catch (const std::runtime_error& e) {
    throw SourceError(e.what());
  }
  std::error_code ec;
  if (!overwrite && std::filesystem::exists(folder / "rgb.txt")) {
    throw SourceError(folder.string() +
                      ": already holds a TUM sequence (rgb.txt); not overwriting it (--overwrite "
                      "writes over it)");
  }
  for (const char* sub : {"rgb", "depth"}) {
    std::filesystem::create_directories(folder / sub, ec);
    if (ec) throw SourceError((folder / sub).string() + ": cannot create folder: " + ec.message());
  }
  impl_->rgb_list = open_list(folder / "rgb.txt", "# color images\n# written by slamadapt\n# timestamp filename\n");
  impl_->depth_list = open_list(folder / "depth.txt", "# depth maps\n# written by slamadapt\n# timestamp filename\n");
  impl_->gt_list = open_list(folder / "groundtruth.txt",
                             "# ground truth trajectory\n# written by slamadapt\n# timestamp tx ty tz qx qy qz qw\n");
}

TumWriter::~TumWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // Destructors do not throw; call close() to see the error.
  }
}

void TumWriter::write(const Frame& frame) {
  Impl& s = *impl_;
  if (s.closed) throw SourceError(s.folder.string() + ": writer already closed");
  if (!(frame.t_s > s.last_t)) {
    throw SourceError(s.folder.string() + ": frame stamps must increase (got " + std::to_string(frame.t_s) +
                      " after " + std::to_string(s.last_t) + ")");
  }
  if (frame.depth_m.width != frame.width() || frame.depth_m.height != frame.height()) {
    throw SourceError(s.folder.string() + ": frame depth and intensity sizes differ");
  }
  const std::string stamp = detail::tum_stamp(frame.t_s);
  const int w = frame.width(), h = frame.height();
  if (!frame.colour.empty()) {
    const cv::Mat rgb(h, w, CV_8UC3, const_cast<Rgb8*>(frame.colour.data()));
    cv::cvtColor(rgb, s.bgr, cv::COLOR_RGB2BGR);
  } else {
    const cv::Mat grey(h, w, CV_8UC1, const_cast<std::uint8_t*>(frame.intensity.data()));
    cv::cvtColor(grey, s.bgr, cv::COLOR_GRAY2BGR);
  }
  s.depth16.create(h, w, CV_16UC1);
  for (int y = 0; y < h; ++y) {
    const float* src = frame.depth_m.row(y);
    auto* dst = s.depth16.ptr<std::uint16_t>(y);
    for (int x = 0; x < w; ++x) {
      const double v = valid_depth(src[x]) ? std::round(double(src[x]) * 5000.0) : 0.0;
      dst[x] = v > 65535.0 ? 0 : std::uint16_t(v);
    }
  }
  const std::string rgb_name = "rgb/" + stamp + ".png";
  const std::string depth_name = "depth/" + stamp + ".png";
  if (!cv::imwrite((s.folder / rgb_name).string(), s.bgr)) {
    throw SourceError((s.folder / rgb_name).string() + ": cannot write image");
  }
  if (!cv::imwrite((s.folder / depth_name).string(), s.depth16)) {
    throw SourceError((s.folder / depth_name).string() + ": cannot write image");
  }
  // The lines go out after both images and each list is flushed per frame, whole lines only: a
  // record stopped at any point (SIGKILL included) leaves lists that name only written images.
  s.rgb_list->append(stamp + ' ' + rgb_name + '\n');
  s.depth_list->append(stamp + ' ' + depth_name + '\n');
  if (frame.T_world_cam_gt) {
    const Eigen::Vector3d t = frame.T_world_cam_gt->translation();
    const Eigen::Quaterniond q(frame.T_world_cam_gt->linear());
    s.gt_list->append(stamp + detail::format_text(" %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
                                                  t.x(),
                                                  t.y(),
                                                  t.z(),
                                                  q.x(),
                                                  q.y(),
                                                  q.z(),
                                                  q.w()));
  }
  for (OutputFile* list : {s.rgb_list.get(), s.depth_list.get(), s.gt_list.get()}) {
    if (!list->flush()) throw SourceError(list->error());
  }
  s.last_t = frame.t_s;
  ++frames_written_;
}

void TumWriter::close() {
  Impl& s = *impl_;
  if (s.closed) return;
  s.closed = true;
  std::string errors;
  for (OutputFile* list : {s.rgb_list.get(), s.depth_list.get(), s.gt_list.get()}) {
    if (!list->close()) errors += (errors.empty() ? "" : "; ") + list->error();
  }
  if (!errors.empty()) throw SourceError(errors);
}

RecordResult record_to_tum(FrameSource& source,
                           const std::filesystem::path& folder,
                           std::int64_t max_frames,
                           bool overwrite,
                           const std::atomic<bool>* stop) {
  TumWriter writer(folder, overwrite);
  {
    const Intrinsics& K = source.info().intrinsics;
    std::ostringstream calib;
    calib << "# fx fy cx cy (pixels) of " << source.info().uri << "\n"
          << K.fx << ' ' << K.fy << ' ' << K.cx << ' ' << K.cy << '\n';
    OutputFile file((folder / "calibration.txt").string());
    file.append(calib.str());
    if (!file.close()) throw SourceError(file.error());
  }
  RecordResult result;
  Frame frame;
  const InterruptWatcher watcher(source, stop);  // a source that waits (a camera) hears the stop
  while (max_frames < 0 || writer.frames_written() < max_frames) {
    if (stop != nullptr && stop->load()) {
      result.interrupted = true;
      break;
    }
    const PullResult r = source.next(frame);
    if (r.status == PullStatus::kEnd) {
      result.interrupted = stop != nullptr && stop->load();
      break;
    }
    if (r.status == PullStatus::kFailed) {
      result.source_failed = true;
      result.failure = r.reason;
      break;
    }
    if (r.status == PullStatus::kSkipped) {
      ++result.frames_skipped;
      result.last_skip_reason = r.reason;
      continue;
    }
    writer.write(frame);
  }
  writer.close();
  result.frames_written = writer.frames_written();
  return result;
}

}  // namespace slamadapt::runtime
