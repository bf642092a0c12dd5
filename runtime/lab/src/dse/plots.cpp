// PNG plots of a DSE (OpenCV drawing; no plotting library on the target): figure 6 (ATE against
// time per frame, front highlighted, default marked) and figure 3 (ATE against divergence across
// drop rates).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "slamadapt/runtime/lab/dse_runner.hpp"

namespace slamadapt::runtime {

namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(170, 170, 170), kRed(30, 30, 220), kBlue(200, 90, 20),
    kWhite(255, 255, 255);

std::string tick_text(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

/// One panel: axes with ticks in a rectangle of the image, mapping data to pixels.
class Panel {
 public:
  Panel(cv::Mat& image, cv::Rect area, double x0, double x1, double y0, double y1)
      : image_(image), area_(area) {
    // Pad the data range by 5% so that points do not sit on the axes.
    const double px = (x1 - x0) > 0 ? 0.05 * (x1 - x0) : std::max(1e-9, std::abs(x0) * 0.1 + 1e-9);
    const double py = (y1 - y0) > 0 ? 0.05 * (y1 - y0) : std::max(1e-9, std::abs(y0) * 0.1 + 1e-9);
    x0_ = x0 - px;
    x1_ = x1 + px;
    y0_ = y0 - py;
    y1_ = y1 + py;
    plot_ = cv::Rect(area.x + 70, area.y + 48, area.width - 90, area.height - 98);
  }
  cv::Point at(double x, double y) const {
    const double u = (x - x0_) / (x1_ - x0_);
    const double v = (y - y0_) / (y1_ - y0_);
    return {plot_.x + int(std::lround(u * plot_.width)),
            plot_.y + plot_.height - int(std::lround(v * plot_.height))};
  }
  void axes(const std::string& title, const std::string& x_label, const std::string& y_label) {
    cv::rectangle(image_, plot_, kBlack, 1);
    for (int i = 0; i <= 4; ++i) {
      const double x = x0_ + (x1_ - x0_) * i / 4.0;
      const double y = y0_ + (y1_ - y0_) * i / 4.0;
      const cv::Point px = at(x, y0_), py = at(x0_, y);
      cv::line(image_, px, px + cv::Point(0, 5), kBlack, 1);
      cv::putText(image_, tick_text(x), px + cv::Point(-18, 20), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  kBlack, 1, cv::LINE_AA);
      cv::line(image_, py, py - cv::Point(5, 0), kBlack, 1);
      cv::putText(image_, tick_text(y), py + cv::Point(-62, 4), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  kBlack, 1, cv::LINE_AA);
    }
    cv::putText(image_, title, {area_.x + 10, area_.y + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kBlack,
                1, cv::LINE_AA);
    cv::putText(image_, x_label, {plot_.x + plot_.width / 2 - 60, plot_.y + plot_.height + 40},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1, cv::LINE_AA);
    // Vertical y label: draw horizontally above the axis (OpenCV has no rotated text).
    cv::putText(image_, y_label, {plot_.x - 60, plot_.y - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.4, kBlack,
                1, cv::LINE_AA);
  }

 private:
  cv::Mat& image_;
  cv::Rect area_;
  cv::Rect plot_;
  double x0_ = 0, x1_ = 1, y0_ = 0, y1_ = 1;
};

void write_png(const std::string& path, const cv::Mat& image) {
  if (!cv::imwrite(path, image)) throw std::runtime_error(path + ": cannot write the PNG plot");
}

}  // namespace

void plot_ate_vs_time(const std::vector<profiles::SampleRecord>& records,
                      const std::vector<profiles::Objective>& objectives, const std::string& path,
                      const std::string& title) {
  cv::Mat image(600, 800, CV_8UC3, kWhite);
  std::vector<const profiles::SampleRecord*> ok;
  for (const auto& r : records) {
    if (r.ok && std::isfinite(r.ate_m) && std::isfinite(r.time_per_frame_ms)) ok.push_back(&r);
  }
  if (ok.empty()) {
    cv::putText(image, "no successful sample", {250, 300}, cv::FONT_HERSHEY_SIMPLEX, 0.8, kBlack);
    write_png(path, image);
    return;
  }
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto* r : ok) {
    x0 = std::min(x0, r->time_per_frame_ms);
    x1 = std::max(x1, r->time_per_frame_ms);
    y0 = std::min(y0, r->ate_m);
    y1 = std::max(y1, r->ate_m);
  }
  Panel panel(image, {0, 0, 800, 600}, x0, x1, y0, y1);
  panel.axes(title, "time per frame (ms)", "ATE RMSE (m)");
  for (const auto* r : ok) cv::circle(image, panel.at(r->time_per_frame_ms, r->ate_m), 3, kGrey, -1);
  std::vector<std::size_t> front = profiles::pareto_front(records, objectives);
  std::sort(front.begin(), front.end(), [&](std::size_t a, std::size_t b) {
    return records[a].time_per_frame_ms < records[b].time_per_frame_ms;
  });
  for (std::size_t k = 0; k < front.size(); ++k) {
    const auto& r = records[front[k]];
    const cv::Point p = panel.at(r.time_per_frame_ms, r.ate_m);
    if (k > 0) {
      const auto& q = records[front[k - 1]];
      cv::line(image, panel.at(q.time_per_frame_ms, q.ate_m), p, kRed, 1, cv::LINE_AA);
    }
    cv::circle(image, p, 5, kRed, -1, cv::LINE_AA);
  }
  for (const auto* r : ok) {
    if (r->point.id != 0) continue;
    const cv::Point p = panel.at(r->time_per_frame_ms, r->ate_m);
    cv::drawMarker(image, p, kBlue, cv::MARKER_STAR, 18, 2);
    cv::putText(image, "default", p + cv::Point(10, -8), cv::FONT_HERSHEY_SIMPLEX, 0.5, kBlue, 1,
                cv::LINE_AA);
  }
  cv::circle(image, {600, 50}, 3, kGrey, -1);
  cv::putText(image, "sample", {612, 55}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1, cv::LINE_AA);
  cv::circle(image, {600, 70}, 5, kRed, -1);
  cv::putText(image, "Pareto front", {612, 75}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1,
              cv::LINE_AA);
  cv::drawMarker(image, {600, 90}, kBlue, cv::MARKER_STAR, 12, 2);
  cv::putText(image, "default config", {612, 95}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1,
              cv::LINE_AA);
  write_png(path, image);
}

void plot_ate_vs_divergence(const std::vector<profiles::SampleRecord>& records,
                            const std::vector<std::string>& measures, const std::string& statistic,
                            const std::string& path, const std::string& title) {
  const int cols = std::min<int>(3, std::max<int>(1, int(measures.size())));
  const int rows = (int(measures.size()) + cols - 1) / cols;
  cv::Mat image(std::max(1, rows) * 400 + 30, cols * 450, CV_8UC3, kWhite);
  cv::putText(image, title, {10, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, kBlack, 1, cv::LINE_AA);
  for (std::size_t m = 0; m < measures.size(); ++m) {
    std::vector<std::pair<double, double>> xy;
    std::vector<int> keep;
    std::vector<bool> lost;
    for (const auto& r : records) {
      // Default configuration across drop rates; samples that failed only by losing track still
      // have an ATE and are drawn hollow.
      if (r.point.origin != "default" || r.frames_processed == 0) continue;
      const auto it = r.divergence.find(measures[m]);
      if (it == r.divergence.end()) continue;
      const double x = profiles::statistic(it->second, statistic);
      if (!std::isfinite(x) || !std::isfinite(r.ate_m)) continue;
      xy.emplace_back(x, r.ate_m);
      keep.push_back(r.point.keep_every);
      lost.push_back(!r.ok);
    }
    const cv::Rect area(int(m % std::size_t(cols)) * 450, 30 + int(m / std::size_t(cols)) * 400,
                        450, 400);
    if (xy.empty()) {
      cv::putText(image, measures[m] + ": no data", area.tl() + cv::Point(100, 200),
                  cv::FONT_HERSHEY_SIMPLEX, 0.5, kBlack);
      continue;
    }
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (auto [x, y] : xy) {
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
    Panel panel(image, area, x0, x1, y0, y1);
    std::vector<double> xs, ys;
    for (auto [x, y] : xy) {
      xs.push_back(x);
      ys.push_back(y);
    }
    char heading[128];
    std::snprintf(heading, sizeof heading, "%s (%s): Spearman %.2f", measures[m].c_str(),
                  statistic.c_str(), profiles::spearman(xs, ys));
    panel.axes(heading, statistic + " divergence of the stream SLAM got",
               "ATE (m); hollow = tracking lost on > half the frames");
    for (std::size_t i = 0; i < xy.size(); ++i) {
      const cv::Point p = panel.at(xy[i].first, xy[i].second);
      cv::circle(image, p, 5, kRed, lost[i] ? 1 : -1, cv::LINE_AA);
      cv::putText(image, "k=" + std::to_string(keep[i]) + (lost[i] ? " (lost)" : ""),
                  p + cv::Point(6, -6),
                  cv::FONT_HERSHEY_SIMPLEX, 0.4, kBlack, 1, cv::LINE_AA);
    }
  }
  write_png(path, image);
}

}  // namespace slamadapt::runtime
