#include "slamadapt/runtime/report/run_traces.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "slamadapt/base/parse_number.hpp"

namespace slamadapt::runtime {
namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double cell_number(const std::string& s) {
  if (s == "nan") return NAN;
  const std::optional<double> v = to_number(s);
  return v ? *v : NAN;
}

void add_point(Trace& trace, double t_s, double value) {
  if (std::isnan(value)) return;
  trace.t_s.push_back(t_s);
  trace.value.push_back(value);
}

void thin(Trace& trace, std::size_t max_points) {
  const std::size_t n = trace.t_s.size();
  if (n <= max_points || max_points < 2) return;
  Trace out;
  for (std::size_t k = 0; k < max_points; ++k) {
    const std::size_t i = k * (n - 1) / (max_points - 1);
    out.t_s.push_back(trace.t_s[i]);
    out.value.push_back(trace.value[i]);
  }
  trace = std::move(out);
}

nlohmann::json trace_json(const Trace& trace) {
  return {{"t_s", trace.t_s}, {"value", trace.value}};
}

}  // namespace

std::vector<FrameRow> read_frame_rows(const std::string& frames_csv) {
  std::ifstream in(frames_csv);
  if (!in) throw std::runtime_error(frames_csv + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(frames_csv + ": empty (no header)");
  const std::vector<std::string> header = split_csv(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  for (const char* need : {"t_s", "delta_i", "delta_d", "tau_i", "tau_d", "battery_soc", "decision",
                           "reason", "gate_reason", "profile", "pose_status", "keep_fraction"}) {
    if (!col.count(need)) {
      throw std::runtime_error(frames_csv + ":1: no column '" + std::string(need) + "'");
    }
  }
  std::vector<FrameRow> rows;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    const auto cells = split_csv(line);
    if (cells.size() < header.size()) {
      throw std::runtime_error(frames_csv + ":" + std::to_string(line_no) + ": " +
                               std::to_string(cells.size()) + " fields, expected " +
                               std::to_string(header.size()));
    }
    FrameRow r;
    const auto at = [&](const char* name) -> const std::string& { return cells[col[name]]; };
    r.t_s = cell_number(at("t_s"));
    r.delta_i = cell_number(at("delta_i"));
    r.delta_d = cell_number(at("delta_d"));
    r.tau_i = cell_number(at("tau_i"));
    r.tau_d = cell_number(at("tau_d"));
    r.battery_soc = cell_number(at("battery_soc"));
    r.keep_fraction = cell_number(at("keep_fraction"));
    const auto optional_at = [&](const char* name) {
      const auto it = col.find(name);
      return it == col.end() ? NAN : cell_number(cells[it->second]);
    };
    r.switch_stat_i = optional_at("switch_stat_i");
    r.switch_stat_d = optional_at("switch_stat_d");
    r.bound_i = optional_at("bound_i");
    r.bound_d = optional_at("bound_d");
    r.decision = at("decision");
    r.reason = at("reason");
    r.gate_reason = at("gate_reason");
    r.profile = at("profile");
    r.pose_status = at("pose_status");
    rows.push_back(std::move(r));
  }
  return rows;
}

RunTraces summarise_rows(const std::vector<FrameRow>& rows, std::size_t max_points) {
  RunTraces out;
  out.frames = rows.size();
  double t0 = NAN;
  for (const FrameRow& r : rows) {
    if (std::isnan(t0) && !std::isnan(r.t_s)) t0 = r.t_s;
  }
  bool in_loss = false;
  for (const FrameRow& r : rows) {
    out.kept_by_gate += r.kept_by_gate();
    const double t = r.t_s - t0;
    add_point(out.battery_soc, t, r.battery_soc);
    add_point(out.keep_fraction, t, r.keep_fraction);
    add_point(out.tau_i, t, r.tau_i);
    if (!r.processed()) continue;  // a dropped frame neither starts nor ends a loss
    ++out.processed;
    if (r.lost()) {
      ++out.lost;
      if (!in_loss) out.loss_spans.push_back({t, t, 0});
      out.loss_spans.back().t_end_s = t;
      ++out.loss_spans.back().frames;
      in_loss = true;
    } else {
      in_loss = false;
    }
  }
  thin(out.battery_soc, max_points);
  thin(out.keep_fraction, max_points);
  thin(out.tau_i, max_points);
  return out;
}

std::string run_traces_json(const RunTraces& t) {
  nlohmann::json spans = nlohmann::json::array();
  for (const LossSpan& s : t.loss_spans) {
    spans.push_back({{"t_start_s", s.t_start_s}, {"t_end_s", s.t_end_s}, {"frames", s.frames}});
  }
  const nlohmann::json j = {
      {"tracking",
       {{"processed_frames", t.processed},
        {"lost_frames", t.lost},
        {"loss_spans", spans}}},
      {"traces",
       {{"times", "seconds since the first frame; at most 200 points each"},
        {"battery_soc", trace_json(t.battery_soc)},
        {"keep_fraction", trace_json(t.keep_fraction)},
        {"tau_i", trace_json(t.tau_i)}}}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string tracking_line(const RunTraces& t) {
  char line[256];
  if (t.lost == 0) {
    std::snprintf(line, sizeof line, "tracking: never lost (%zu processed frames)", t.processed);
    return line;
  }
  const LossSpan* longest = &t.loss_spans.front();
  for (const LossSpan& s : t.loss_spans) {
    if (s.frames > longest->frames) longest = &s;
  }
  std::snprintf(line, sizeof line,
                "tracking: lost %zu of %zu processed frames in %zu span%s (first at %.2f s, "
                "longest %zu frames from %.2f s)",
                t.lost, t.processed, t.loss_spans.size(), t.loss_spans.size() == 1 ? "" : "s",
                t.loss_spans.front().t_start_s, longest->frames, longest->t_start_s);
  return line;
}

}  // namespace slamadapt::runtime
