// gate-eval's plot.png (OpenCV drawing): per stream, ATE against the kept fraction.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "slamadapt/runtime/lab/gate_eval.hpp"

namespace slamadapt::runtime {

namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(150, 150, 150), kBlue(200, 90, 20), kWhite(255, 255, 255);

/// Colours of the gates' lines (BGR), in the order of the gates.
cv::Scalar gate_colour(std::size_t i) {
  static const cv::Scalar palette[] = {
      {30, 30, 220}, {40, 160, 40}, {180, 60, 180}, {0, 140, 255}, {160, 140, 0}, {90, 90, 160}};
  return palette[i % (sizeof palette / sizeof palette[0])];
}

std::string tick_text(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buffer;
}

void text(cv::Mat& image,
          const std::string& s,
          cv::Point at,
          double scale = 0.42,
          const cv::Scalar& colour = kBlack) {
  cv::putText(image, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

void dashed_line(cv::Mat& image, cv::Point a, cv::Point b, const cv::Scalar& colour) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  const int dashes = std::max(1, int(length / 8));
  for (int k = 0; k < dashes; k += 2) {
    const double s0 = double(k) / dashes, s1 = std::min(1.0, double(k + 1) / dashes);
    cv::line(image,
             {int(a.x + (b.x - a.x) * s0), int(a.y + (b.y - a.y) * s0)},
             {int(a.x + (b.x - a.x) * s1), int(a.y + (b.y - a.y) * s1)},
             colour,
             2,
             cv::LINE_AA);
  }
}

/// Kept fraction in [0, 1] on x, ATE from 0 to the largest value (+8%) on y.
class Axes {
 public:
  Axes(cv::Rect plot, double y_max) : plot_(plot), y_max_(y_max > 0 ? 1.08 * y_max : 1.0) {}
  [[nodiscard]] cv::Point at(double x, double y) const {
    return {
        plot_.x + int(std::lround(std::clamp(x, 0.0, 1.0) * plot_.width)),
        plot_.y + plot_.height - int(std::lround(std::clamp(y / y_max_, 0.0, 1.0) * plot_.height))};
  }
  void draw(cv::Mat& image) const {
    cv::rectangle(image, plot_, kBlack, 1);
    for (int i = 0; i <= 4; ++i) {
      const cv::Point px = at(i / 4.0, 0.0), py = at(0.0, y_max_ * i / 4.0);
      cv::line(image, px, px + cv::Point(0, 5), kBlack, 1);
      text(image, tick_text(i / 4.0), px + cv::Point(-12, 20), 0.4);
      cv::line(image, py, py - cv::Point(5, 0), kBlack, 1);
      text(image, tick_text(y_max_ * i / 4.0), py + cv::Point(-52, 4), 0.4);
    }
    text(image,
         "kept fraction (kept / frames in)",
         {plot_.x + plot_.width / 2 - 110, plot_.y + plot_.height + 40});
    text(image, "ATE RMSE (m)", {plot_.x - 55, plot_.y - 10});
  }

 private:
  cv::Rect plot_;
  double y_max_;
};

struct XY {
  double x = 0.0, y = 0.0;
  bool at_budget = true;
};

void polyline(cv::Mat& image, const Axes& axes, std::vector<XY> points, const cv::Scalar& colour) {
  std::sort(points.begin(), points.end(), [](const XY& a, const XY& b) { return a.x < b.x; });
  for (std::size_t i = 1; i < points.size(); ++i) {
    cv::line(image,
             axes.at(points[i - 1].x, points[i - 1].y),
             axes.at(points[i].x, points[i].y),
             colour,
             2,
             cv::LINE_AA);
  }
}

// Throttle: every phase a grey dot; the median over the phases of each K joined in black.
void draw_throttle(cv::Mat& image, const Axes& axes, const std::vector<const GateEvalRow*>& rows) {
  std::vector<XY> medians;
  std::vector<int> ks;
  for (const GateEvalRow* r : rows) {
    if (!r->is_throttle()) continue;
    if (std::isfinite(r->ate_rmse_m)) {
      cv::circle(image, axes.at(r->kept_fraction(), r->ate_rmse_m), 4, kGrey, -1, cv::LINE_AA);
    }
    if (std::find(ks.begin(), ks.end(), r->keep_every) == ks.end()) ks.push_back(r->keep_every);
  }
  for (const int k : ks) {
    std::vector<double> ates, xs;
    for (const GateEvalRow* r : rows) {
      if (r->is_throttle() && r->keep_every == k && std::isfinite(r->ate_rmse_m)) {
        ates.push_back(r->ate_rmse_m);
        xs.push_back(r->kept_fraction());
      }
    }
    if (ates.empty()) continue;
    std::sort(ates.begin(), ates.end());
    const std::size_t n = ates.size();
    const double median = n % 2 ? ates[n / 2] : 0.5 * (ates[n / 2 - 1] + ates[n / 2]);
    double x = 0.0;
    for (const double v : xs) x += v / double(xs.size());
    medians.push_back({x, median, true});
  }
  polyline(image, axes, medians, kBlack);
  for (const XY& m : medians) cv::circle(image, axes.at(m.x, m.y), 5, kBlack, 2, cv::LINE_AA);
}

// Gates: one line each through the budgets and the nearby budgets.
void draw_gates(cv::Mat& image,
                const Axes& axes,
                const std::vector<const GateEvalRow*>& rows,
                const std::vector<std::string>& gates) {
  for (std::size_t g = 0; g < gates.size(); ++g) {
    std::vector<XY> points;
    for (const GateEvalRow* r : rows) {
      if (r->policy == gates[g] && std::isfinite(r->ate_rmse_m)) {
        points.push_back({r->kept_fraction(), r->ate_rmse_m, r->budget_factor == 1.0});
      }
    }
    polyline(image, axes, points, gate_colour(g));
    for (const XY& p : points) {
      cv::circle(image, axes.at(p.x, p.y), 5, gate_colour(g), p.at_budget ? -1 : 2, cv::LINE_AA);
    }
  }
}

// Legend, right of the plot.
void draw_legend(cv::Mat& image, cv::Rect area, const std::vector<std::string>& gates) {
  const int lx = area.x + area.width - 215;
  int ly = area.y + 70;
  dashed_line(image, {lx, ly}, {lx + 24, ly}, kBlue);
  text(image, "every frame", {lx + 32, ly + 4});
  ly += 22;
  cv::circle(image, {lx + 12, ly}, 4, kGrey, -1, cv::LINE_AA);
  text(image, "throttle, each phase", {lx + 32, ly + 4});
  ly += 22;
  cv::line(image, {lx, ly}, {lx + 24, ly}, kBlack, 2, cv::LINE_AA);
  text(image, "throttle median", {lx + 32, ly + 4});
  for (std::size_t g = 0; g < gates.size(); ++g) {
    ly += 22;
    cv::line(image, {lx, ly}, {lx + 24, ly}, gate_colour(g), 2, cv::LINE_AA);
    cv::circle(image, {lx + 12, ly}, 4, gate_colour(g), -1, cv::LINE_AA);
    text(image, gates[g], {lx + 32, ly + 4}, 0.38);
  }
  ly += 22;
  text(image, "filled: at budget F", {lx, ly + 4}, 0.38);
  ly += 18;
  text(image, "hollow: nearby budgets", {lx, ly + 4}, 0.38);
}

void draw_panel(cv::Mat& image,
                cv::Rect area,
                const std::vector<const GateEvalRow*>& rows,
                const std::string& heading,
                const std::vector<std::string>& gates) {
  double y_max = 0.0;
  std::size_t missing = 0;
  for (const GateEvalRow* r : rows) {
    if (std::isfinite(r->ate_rmse_m)) {
      y_max = std::max(y_max, r->ate_rmse_m);
    } else {
      ++missing;
    }
  }
  const Axes axes({area.x + 70, area.y + 60, area.width - 300, area.height - 120}, y_max);
  axes.draw(image);
  std::string title = heading;
  if (missing > 0) title += " (" + std::to_string(missing) + " runs without ATE not drawn)";
  text(image, title, {area.x + 10, area.y + 18}, 0.5);

  // Every frame: a dashed horizontal line.
  for (const GateEvalRow* r : rows) {
    if (r->is_every() && std::isfinite(r->ate_rmse_m)) {
      dashed_line(image, axes.at(0.0, r->ate_rmse_m), axes.at(1.0, r->ate_rmse_m), kBlue);
    }
  }
  draw_throttle(image, axes, rows);
  draw_gates(image, axes, rows, gates);
  draw_legend(image, area, gates);
}

}  // namespace

void write_gate_eval_plot(const std::string& path,
                          const std::vector<GateEvalRow>& rows,
                          const std::string& title) {
  int segments = 0;
  std::vector<std::string> gates;
  for (const auto& r : rows) {
    segments = std::max(segments, r.segment);
    if (r.is_gate() && std::find(gates.begin(), gates.end(), r.policy) == gates.end()) {
      gates.push_back(r.policy);
    }
  }
  constexpr int kPanelW = 900, kPanelH = 480, kHeader = 30;
  const int panels = segments + 1;
  const int cols = panels > 1 ? 2 : 1;
  const int panel_rows = (panels + cols - 1) / cols;
  cv::Mat image(kHeader + panel_rows * kPanelH, cols * kPanelW, CV_8UC3, kWhite);
  text(image, "gate-eval: " + title, {10, 20}, 0.55);
  for (int s = 0; s <= segments; ++s) {
    std::vector<const GateEvalRow*> of_stream;
    for (const auto& r : rows) {
      if (r.segment == s) of_stream.push_back(&r);
    }
    if (of_stream.empty()) continue;
    const GateEvalRow& first = *of_stream.front();
    std::string heading =
        s == 0 ? "whole stream" : "segment " + std::to_string(s) + "/" + std::to_string(segments);
    heading += ", frames " + std::to_string(first.begin) + "-" +
               (first.end < 0 ? std::string("end") : std::to_string(first.end - 1));
    const cv::Rect area((s % cols) * kPanelW, kHeader + (s / cols) * kPanelH, kPanelW, kPanelH);
    draw_panel(image, area, of_stream, heading, gates);
  }
  bool written = false;
  try {
    written = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write the PNG plot (" + e.what() + ")");
  }
  if (!written) throw std::runtime_error(path + ": cannot write the PNG plot");
}

}  // namespace slamadapt::runtime
