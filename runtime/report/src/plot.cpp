// The timeline plot of a run (plot.png), drawn with OpenCV from frames.csv and events.jsonl.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "slamadapt/runtime/report/outputs.hpp"
#include "slamadapt/runtime/report/run_traces.hpp"
#include "slamadapt/base/output_file.hpp"

namespace slamadapt::runtime {

namespace {

struct Point {
  double t = 0.0;
  double delta_i = NAN, delta_d = NAN, tau_i = NAN, tau_d = NAN;
  double stat_i = NAN, stat_d = NAN, bound_i = NAN, bound_d = NAN;
  bool kept = false;
  bool kept_by_gate = false;
  bool slam_drop = false;
  int profile = 0;
};

/// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `n` ticks over `range`.
double nice_step(double range, int n) {
  if (!(range > 0)) return 1.0;
  const double raw = range / n;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p;
  return (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
}

std::string label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

const cv::Scalar kBlack(0, 0, 0), kGrey(170, 170, 170), kGreen(40, 160, 40), kRed(30, 30, 220),
    kBlue(200, 90, 20), kLight(235, 235, 235), kDark(60, 60, 60), kBoundRed(40, 40, 190),
    kTeal(150, 150, 0);

/// A profile switch from events.jsonl.
struct SwitchMark {
  double t = 0.0;
  std::string to_profile;
  std::string reason;  ///< the reason's first word: bound_exceeded, calm, forced, ...
};

/// The profile_switch events of an events.jsonl (empty path: none). Throws std::runtime_error
/// naming the file and line when it cannot be opened or a line is not JSON.
std::vector<SwitchMark> read_switches(const std::string& events_jsonl) {
  std::vector<SwitchMark> out;
  if (events_jsonl.empty()) return out;
  std::ifstream in(events_jsonl);
  if (!in) throw std::runtime_error(events_jsonl + ": cannot open");
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      throw std::runtime_error(events_jsonl + ":" + std::to_string(line_no) + ": not a JSON object");
    }
    if (j.value("kind", std::string()) != "profile_switch") continue;
    const auto t = j.find("t_s");
    if (t == j.end() || !t->is_number()) continue;  // a command before the first frame
    SwitchMark m;
    m.t = t->get<double>();
    m.to_profile = j.value("to_profile", std::string());
    const std::string reason = j.value("reason", std::string());
    m.reason = reason.substr(0, reason.find(':'));
    out.push_back(std::move(m));
  }
  return out;
}

cv::Scalar switch_colour(const SwitchMark& m) {
  if (m.reason == "bound_exceeded" || m.reason == "out_of_envelope") return kRed;
  if (m.reason == "calm") return kGreen;
  return kDark;
}

cv::Scalar band_colour(int i) {
  static const cv::Scalar palette[] = {{250, 230, 200}, {200, 230, 250}, {210, 250, 210},
                                       {240, 210, 240}, {200, 240, 250}, {230, 230, 200}};
  return palette[i % 6];
}

void dashed_line(cv::Mat& img, cv::Point a, cv::Point b, const cv::Scalar& c) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const int dashes = std::max(1, int(len / 8));
  for (int k = 0; k < dashes; k += 2) {
    const double s0 = double(k) / dashes, s1 = std::min(1.0, double(k + 1) / dashes);
    cv::line(img, {int(a.x + (b.x - a.x) * s0), int(a.y + (b.y - a.y) * s0)},
             {int(a.x + (b.x - a.x) * s1), int(a.y + (b.y - a.y) * s1)}, c, 2, cv::LINE_AA);
  }
}

struct Panel {
  cv::Rect area;
  double t0, t1, y_max;
  int x(double t) const {
    return area.x + int(std::lround((t - t0) / std::max(1e-9, t1 - t0) * area.width));
  }
  int y(double v) const {
    const double c = std::clamp(v / y_max, 0.0, 1.0);
    return area.y + area.height - int(std::lround(c * area.height));
  }
};

void draw_panel(cv::Mat& img, const Panel& p, const std::vector<Point>& pts, bool intensity,
                const std::string& ylabel, const std::vector<std::string>& profile_names) {
  // Profile bands behind everything.
  for (std::size_t i = 0; i < pts.size();) {
    std::size_t j = i;
    while (j + 1 < pts.size() && pts[j + 1].profile == pts[i].profile) ++j;
    const double ta = i == 0 ? p.t0 : 0.5 * (pts[i - 1].t + pts[i].t);
    const double tb = j + 1 == pts.size() ? p.t1 : 0.5 * (pts[j].t + pts[j + 1].t);
    cv::rectangle(img, {p.x(ta), p.area.y}, {p.x(tb), p.area.y + p.area.height},
                  band_colour(pts[i].profile), cv::FILLED);
    i = j + 1;
  }
  (void)profile_names;
  // Grid and axes.
  const double ys = nice_step(p.y_max, 5);
  for (double v = 0; v <= p.y_max * 1.0001; v += ys) {
    cv::line(img, {p.area.x, p.y(v)}, {p.area.x + p.area.width, p.y(v)}, kLight, 1);
    cv::putText(img, label(v), {p.area.x - 60, p.y(v) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack,
                1, cv::LINE_AA);
  }
  const double xs = nice_step(p.t1 - p.t0, 10);
  for (double rel = 0.0; p.t0 + rel <= p.t1 + 1e-9; rel += xs) {
    const double t = p.t0 + rel;
    cv::line(img, {p.x(t), p.area.y + p.area.height}, {p.x(t), p.area.y + p.area.height + 5},
             kBlack, 1);
    cv::putText(img, label(t - p.t0), {p.x(t) - 12, p.area.y + p.area.height + 20},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1, cv::LINE_AA);
  }
  cv::rectangle(img, p.area, kBlack, 1);
  cv::putText(img, ylabel, {p.area.x + 8, p.area.y + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.55, kBlack, 1,
              cv::LINE_AA);
  // Threshold line (tau per frame, dashed).
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const double a = intensity ? pts[i - 1].tau_i : pts[i - 1].tau_d;
    const double b = intensity ? pts[i].tau_i : pts[i].tau_d;
    if (std::isnan(a) || std::isnan(b)) continue;
    dashed_line(img, {p.x(pts[i - 1].t), p.y(a)}, {p.x(pts[i].t), p.y(b)}, kBlue);
  }
  // The active profile's bound (steps) and the switcher's statistic s: a switch up happens where
  // s rises above the bound.
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const double a = intensity ? pts[i - 1].bound_i : pts[i - 1].bound_d;
    const double b = intensity ? pts[i].bound_i : pts[i].bound_d;
    if (std::isnan(a) || std::isnan(b)) continue;
    // Crisp (not anti-aliased): the steps are exact, and the run's tests find them by colour.
    cv::line(img, {p.x(pts[i - 1].t), p.y(a)}, {p.x(pts[i].t), p.y(a)}, kBoundRed, 2, cv::LINE_8);
    if (a != b) {
      cv::line(img, {p.x(pts[i].t), p.y(a)}, {p.x(pts[i].t), p.y(b)}, kBoundRed, 2, cv::LINE_8);
    }
  }
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const double a = intensity ? pts[i - 1].stat_i : pts[i - 1].stat_d;
    const double b = intensity ? pts[i].stat_i : pts[i].stat_d;
    if (std::isnan(a) || std::isnan(b)) continue;
    cv::line(img, {p.x(pts[i - 1].t), p.y(a)}, {p.x(pts[i].t), p.y(b)}, kDark, 1, cv::LINE_AA);
  }
  // Frames: dropped first (small grey), then kept (green), then SLAM-queue drops (red x).
  for (const auto& q : pts) {
    const double v = intensity ? q.delta_i : q.delta_d;
    if (std::isnan(v) || q.kept || q.slam_drop) continue;
    cv::circle(img, {p.x(q.t), p.y(v)}, 2, kGrey, cv::FILLED, cv::LINE_AA);
  }
  for (const auto& q : pts) {
    const double v = intensity ? q.delta_i : q.delta_d;
    if (std::isnan(v) || !q.kept) continue;
    cv::circle(img, {p.x(q.t), p.y(v)}, 4, kGreen, cv::FILLED, cv::LINE_AA);
  }
  for (const auto& q : pts) {
    const double v = intensity ? q.delta_i : q.delta_d;
    if (std::isnan(v) || !q.slam_drop) continue;
    const cv::Point c{p.x(q.t), p.y(v)};
    cv::line(img, c + cv::Point(-4, -4), c + cv::Point(4, 4), kRed, 2, cv::LINE_AA);
    cv::line(img, c + cv::Point(-4, 4), c + cv::Point(4, -4), kRed, 2, cv::LINE_AA);
  }
}

const cv::Scalar kOrange(0, 140, 255), kPurple(160, 60, 140);

/// Battery state of charge and the budget's keep fraction (both in [0, 1]) against time, and a
/// red tick per lost span along the top edge (the span's extent, at least 3 px wide).
void draw_traces(cv::Mat& img, const Panel& p, const RunTraces& traces, const Trace& kept_1s) {
  cv::rectangle(img, p.area, kBlack, 1);
  for (const double v : {0.0, 0.5, 1.0}) {
    cv::line(img, {p.area.x, p.y(v)}, {p.area.x + p.area.width, p.y(v)}, kLight, 1);
    cv::putText(img, label(v), {p.area.x - 60, p.y(v) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack,
                1, cv::LINE_AA);
  }
  const auto polyline = [&](const Trace& trace, const cv::Scalar& colour) {
    for (std::size_t i = 1; i < trace.t_s.size(); ++i) {
      cv::line(img, {p.x(p.t0 + trace.t_s[i - 1]), p.y(trace.value[i - 1])},
               {p.x(p.t0 + trace.t_s[i]), p.y(trace.value[i])}, colour, 2, cv::LINE_AA);
    }
  };
  polyline(kept_1s, kTeal);
  polyline(traces.battery_soc, kOrange);
  polyline(traces.keep_fraction, kPurple);
  for (const LossSpan& s : traces.loss_spans) {
    const int xa = p.x(p.t0 + s.t_start_s), xb = std::max(p.x(p.t0 + s.t_end_s), xa + 3);
    cv::rectangle(img, {xa, p.area.y + 1}, {xb, p.area.y + 9}, kRed, cv::FILLED);
  }
  std::string legend = "battery state of charge (orange), frames kept over the last 1 s (teal)";
  if (!traces.keep_fraction.t_s.empty()) legend += ", budget keep fraction (purple)";
  legend += ", tracking lost (red)";
  cv::putText(img, legend, {p.area.x + 8, p.area.y + 26}, cv::FONT_HERSHEY_SIMPLEX, 0.5, kBlack, 1,
              cv::LINE_AA);
}

double robust_max(std::vector<double> v, double floor_value) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return floor_value;
  std::sort(v.begin(), v.end());
  const double q = v[std::min(v.size() - 1, std::size_t(0.98 * double(v.size())))];
  return std::max(floor_value, q * 1.25);
}

/// The fraction of frames the gate kept over the last `window_s` of stream, per frame (at most
/// `max_points`, evenly thinned), times relative to the first frame.
Trace kept_fraction_trace(const std::vector<Point>& pts, double window_s, std::size_t max_points) {
  Trace out;
  if (pts.empty()) return out;
  std::size_t lo = 0, kept = 0;
  const std::size_t step = std::max<std::size_t>(1, pts.size() / std::max<std::size_t>(1, max_points));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    kept += pts[i].kept_by_gate;
    while (pts[i].t - pts[lo].t > window_s) kept -= pts[lo++].kept_by_gate;
    if (i % step != 0 && i + 1 != pts.size()) continue;
    out.t_s.push_back(pts[i].t - pts.front().t);
    out.value.push_back(double(kept) / double(i - lo + 1));
  }
  return out;
}

/// Vertical lines across the three panels at each switch, labelled at the top of the first panel
/// (labels alternate between two rows so that neighbours do not overwrite each other).
void draw_switches(cv::Mat& img, const Panel& top, int y_bottom, const std::vector<SwitchMark>& sw) {
  int row = 0;
  for (const SwitchMark& m : sw) {
    if (m.t < top.t0 || m.t > top.t1) continue;
    const int x = top.x(m.t);
    const cv::Scalar c = switch_colour(m);
    for (int y = top.area.y; y < y_bottom; y += 8) cv::line(img, {x, y}, {x, std::min(y + 4, y_bottom)}, c, 1);
    std::string text = "-> " + m.to_profile + " (" + m.reason + ")";
    int base = 0;
    const int w = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &base).width;
    const int tx = std::min(x + 3, top.area.x + top.area.width - w - 2);
    const int ty = top.area.y + 34 + 14 * (row++ % 2);
    cv::rectangle(img, {tx - 1, ty - 11}, {tx + w + 1, ty + 3}, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::putText(img, text, {tx, ty}, cv::FONT_HERSHEY_SIMPLEX, 0.4, c, 1, cv::LINE_AA);
  }
}

/// The plotted points of frames.csv's rows, in time order (rows without a time left out), and
/// `profile_names` in order of first appearance (Point::profile indexes it).
std::vector<Point> points_of(const std::vector<FrameRow>& rows,
                             std::vector<std::string>& profile_names) {
  std::vector<Point> pts;
  for (const FrameRow& r : rows) {
    Point q;
    q.t = r.t_s;
    q.delta_i = r.delta_i;
    q.delta_d = r.delta_d;
    q.tau_i = r.tau_i;
    q.tau_d = r.tau_d;
    q.stat_i = r.switch_stat_i;
    q.stat_d = r.switch_stat_d;
    q.bound_i = r.bound_i;
    q.bound_d = r.bound_d;
    q.kept = r.processed();
    q.kept_by_gate = r.kept_by_gate();
    q.slam_drop = r.reason == "slam_queue_full";
    auto it = std::find(profile_names.begin(), profile_names.end(), r.profile);
    if (it == profile_names.end()) {
      profile_names.push_back(r.profile);
      it = profile_names.end() - 1;
    }
    q.profile = int(it - profile_names.begin());
    if (!std::isnan(q.t)) pts.push_back(q);
  }
  std::sort(pts.begin(), pts.end(), [](const Point& a, const Point& b) { return a.t < b.t; });
  return pts;
}

/// Legend (top right, from x = `left`): markers, then one swatch per profile.
void draw_legend(cv::Mat& img, int left, int width_px,
                 const std::vector<std::string>& profile_names) {
  int lx = left, ly = 52;
  auto legend_text = [&](const std::string& s) {
    cv::putText(img, s, {lx, ly + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kBlack, 1, cv::LINE_AA);
    int base = 0;
    lx += cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &base).width + 22;
    if (lx > width_px - 260) {  // the next entry on a second row
      lx = left;
      ly += 18;
    }
  };
  cv::circle(img, {lx, ly}, 4, kGreen, cv::FILLED, cv::LINE_AA);
  lx += 10;
  legend_text("kept");
  cv::circle(img, {lx, ly}, 2, kGrey, cv::FILLED, cv::LINE_AA);
  lx += 10;
  legend_text("dropped");
  cv::line(img, {lx - 4, ly - 4}, {lx + 4, ly + 4}, kRed, 2);
  cv::line(img, {lx - 4, ly + 4}, {lx + 4, ly - 4}, kRed, 2);
  lx += 10;
  legend_text("dropped: SLAM queue full");
  dashed_line(img, {lx, ly}, {lx + 30, ly}, kBlue);
  lx += 36;
  legend_text("threshold tau");
  cv::line(img, {lx, ly}, {lx + 24, ly}, kDark, 1, cv::LINE_AA);
  lx += 30;
  legend_text("switch statistic s");
  cv::line(img, {lx, ly}, {lx + 24, ly}, kBoundRed, 2, cv::LINE_AA);
  lx += 30;
  legend_text("active MS bound");
  for (std::size_t i = 0; i < profile_names.size(); ++i) {
    cv::rectangle(img, {lx, ly - 7}, {lx + 22, ly + 7}, band_colour(int(i)), cv::FILLED);
    cv::rectangle(img, {lx, ly - 7}, {lx + 22, ly + 7}, kGrey, 1);
    lx += 28;
    legend_text("profile " + profile_names[i]);
  }
}

}  // namespace

void write_divergence_plot(const std::string& frames_csv, const std::string& png_path,
                           const PlotOptions& options) {
  const std::vector<FrameRow> rows = read_frame_rows(frames_csv);
  const RunTraces traces = summarise_rows(rows, std::size_t(options.width_px));
  std::vector<std::string> profile_names;
  const std::vector<Point> pts = points_of(rows, profile_names);

  cv::Mat img(options.height_px, options.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 90, right = 30, top = 88, gap = 60, bottom = 60;
  // Two divergence panels and, below them, a third of their height for battery, budget and loss.
  const int panel_h = (options.height_px - top - 2 * gap - bottom) * 3 / 7;
  const int trace_h = options.height_px - top - 2 * gap - bottom - 2 * panel_h;
  const double t0 = pts.empty() ? 0.0 : pts.front().t;
  const double t1 = pts.empty() ? 1.0 : std::max(pts.back().t, t0 + 1e-3);
  std::vector<double> vi, vd;
  for (const auto& q : pts) {
    vi.push_back(q.delta_i);
    vi.push_back(q.tau_i);
    vi.push_back(q.bound_i);
    vd.push_back(q.delta_d);
    vd.push_back(q.tau_d);
    vd.push_back(q.bound_d);
  }
  const Panel pi{{left, top, options.width_px - left - right, panel_h}, t0, t1,
                 robust_max(vi, 1e-3)};
  const Panel pd{{left, top + panel_h + gap, options.width_px - left - right, panel_h}, t0, t1,
                 robust_max(vd, 1e-3)};
  draw_panel(img, pi, pts, true, options.intensity_label, profile_names);
  draw_panel(img, pd, pts, false, "depth divergence delta_D (nats)", profile_names);
  const Panel pt{{left, top + 2 * (panel_h + gap), options.width_px - left - right, trace_h}, t0, t1,
                 1.0};
  draw_traces(img, pt, traces, kept_fraction_trace(pts, 1.0, std::size_t(options.width_px)));
  const std::vector<SwitchMark> switches = read_switches(options.events_jsonl);
  draw_switches(img, pi, pt.area.y + pt.area.height, switches);
  cv::putText(img, "time since the first frame (s)",
              {options.width_px / 2 - 120, options.height_px - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.55,
              kBlack, 1, cv::LINE_AA);
  std::string title = options.title.empty() ? "slamadapt run" : options.title;
  title += "  (" + std::to_string(traces.frames) + " frames: " +
           std::to_string(traces.kept_by_gate) + " kept by the gate, " +
           std::to_string(traces.processed) + " processed, " + std::to_string(traces.lost) +
           " lost, " + std::to_string(switches.size()) + " switches)";
  cv::putText(img, title, {left, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.7, kBlack, 2, cv::LINE_AA);
  draw_legend(img, left, options.width_px, profile_names);
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error(png_path + ": cannot encode the plot");
  write_file_atomically(png_path, {reinterpret_cast<const char*>(png.data()), png.size()});
}

}  // namespace slamadapt::runtime
