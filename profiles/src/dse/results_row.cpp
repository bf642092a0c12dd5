// The DSE results file's CSV row codec: the header for a pipeline and its measures, one
// SampleRecord to and from a row (windows column included), and the CSV quoting both use.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "results_row.hpp"
#include "slamadapt/profiles/dse.hpp"

namespace slamadapt::profiles {

namespace detail {

const std::vector<std::string>& fixed_columns() {
  static const std::vector<std::string> columns = {
      "id",        "origin",   "keep_every", "ok",        "error",
      "ate_m",     "time_per_frame_ms",      "time_per_input_frame_ms",
      "wall_per_frame_ms", "memory_mb", "cpu_s",    "energy_j_per_frame",     "frames_in",
      "frames_processed",      "frames_lost",             "wall_s"};
  return columns;
}

// Splits one CSV line (RFC 4180 quoting, no embedded newlines). Returns false if a quote is open.
bool split_csv(const std::string& line, std::vector<std::string>& fields) {
  fields.clear();
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(std::move(field));
      field.clear();
    } else {
      field += c;
    }
  }
  fields.push_back(std::move(field));
  return !quoted;
}

std::string join_header(const std::vector<std::string>& header) {
  std::string line;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i > 0) line += ',';
    line += header[i];
  }
  return line;
}

std::int64_t parse_int(const std::string& text, const std::string& column) {
  std::int64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size()) {
    throw DseError("column " + column + ": '" + text + "' is not an integer");
  }
  return v;
}

}  // namespace detail

namespace {

using detail::fixed_columns;
using detail::parse_int;
using detail::parse_row;
using detail::split_csv;

const std::vector<std::string>& ms_stats() {
  static const std::vector<std::string> stats = {"max", "mean", "variance", "p50", "p95", "p99"};
  return stats;
}

std::string format_double(double x) {
  if (!std::isfinite(x)) return "";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, result.ptr);
}

std::string quote(const std::string& field) {
  if (field.find_first_of(",\"\n\r") == std::string::npos) return field;
  std::string q = "\"";
  for (char c : field) {
    if (c == '"') q += "\"\"";
    else if (c == '\n' || c == '\r') q += ' ';
    else q += c;
  }
  return q + "\"";
}

double parse_double(const std::string& text, const std::string& column) {
  if (text.empty()) return SampleRecord::kNaN;
  double v = 0.0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) {
    throw DseError("column " + column + ": '" + text + "' is not a number");
  }
  return v;
}

std::string window_column() {
  std::string c = "windows:";
  for (std::size_t i = 0; i < window_strides().size(); ++i) {
    if (i > 0) c += '+';
    c += policies::to_string(window_strides()[i]);
  }
  c += ':';
  bool first = true;
  for (const policies::StatisticSpec& spec : window_statistic_candidates()) {
    if (!first) c += '|';
    c += spec.name();
    first = false;
  }
  return c;
}

// The measures of a header, in order (from its ms.<measure>.max columns).
std::vector<std::string> header_measures(const std::vector<std::string>& header) {
  std::vector<std::string> measures;
  for (const std::string& c : header) {
    if (c.rfind("ms.", 0) == 0 && c.size() > 7 && c.compare(c.size() - 4, 4, ".max") == 0) {
      measures.push_back(c.substr(3, c.size() - 7));
    }
  }
  return measures;
}

std::vector<std::string> split_on(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return parts;
}

std::string window_number(double x) {
  if (std::isnan(x)) return "nan";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, result.ptr);
}

// The strides and statistics of a windows column "windows:kept+consecutive:raw|q0.5w3|...".
void window_layout(const std::string& column, std::vector<policies::DivergenceStride>& strides,
                   std::vector<policies::StatisticSpec>& stats) {
  std::vector<std::string> parts = split_on(column, ':');
  // "windows:STATS" (results written before the stride was recorded) holds stride kept only.
  if (parts.size() == 2) parts.insert(parts.begin() + 1, "kept");
  if (parts.size() != 3) throw DseError("column " + column + ": expected windows:STRIDES:STATS");
  for (const std::string& t : split_on(parts[1], '+')) {
    const auto stride = policies::parse_divergence_stride(t);
    if (!stride) throw DseError("column " + column + ": unknown stride '" + t + "'");
    strides.push_back(*stride);
  }
  for (const std::string& t : split_on(parts[2], '|')) {
    const auto spec = policies::StatisticSpec::parse(t);
    if (!spec) throw DseError("column " + column + ": unknown statistic '" + t + "'");
    stats.push_back(*spec);
  }
}

std::string format_windows(const SampleRecord& r, const std::vector<std::string>& measures,
                           const std::string& column) {
  std::vector<policies::DivergenceStride> strides;
  std::vector<policies::StatisticSpec> stats;
  window_layout(column, strides, stats);
  std::string out;
  for (std::size_t w = 0; w < r.windows.size(); ++w) {
    const WindowRecord& win = r.windows[w];
    if (w > 0) out += ';';
    out.append(window_number(win.t_begin_s)).append(" ").append(std::to_string(win.frames_in));
    out.append(" ").append(std::to_string(win.kept)).append(" ").append(std::to_string(win.lost));
    out.append(" ").append(window_number(win.rpe_m)).append(" ").append(window_number(win.rpe_deg));
    for (const auto stride : strides) {
      for (const std::string& m : measures) {
        for (const auto& st : stats) {
          const auto it = win.statistic.find(window_statistic_key(m, stride, st));
          out.append(" ").append(window_number(it == win.statistic.end() ? WindowRecord::kNaN
                                                                           : it->second));
        }
      }
    }
  }
  return out;
}

std::vector<WindowRecord> parse_windows(const std::string& text, const std::string& column,
                                        const std::vector<std::string>& measures) {
  std::vector<WindowRecord> windows;
  if (text.empty()) return windows;
  std::vector<policies::DivergenceStride> strides;
  std::vector<policies::StatisticSpec> stats;
  window_layout(column, strides, stats);
  const std::size_t expected = 6 + strides.size() * measures.size() * stats.size();
  for (const std::string& part : split_on(text, ';')) {
    std::vector<std::string> tokens;
    for (const std::string& t : split_on(part, ' ')) tokens.push_back(t);
    if (tokens.size() != expected) {
      throw DseError("column " + column + ": a window has " + std::to_string(tokens.size()) +
                     " numbers, expected " + std::to_string(expected));
    }
    auto number = [&](const std::string& t) {
      return t == "nan" ? WindowRecord::kNaN : parse_double(t, column);
    };
    WindowRecord w;
    w.t_begin_s = number(tokens[0]);
    w.frames_in = parse_int(tokens[1], column);
    w.kept = parse_int(tokens[2], column);
    w.lost = parse_int(tokens[3], column);
    w.rpe_m = number(tokens[4]);
    w.rpe_deg = number(tokens[5]);
    std::size_t k = 6;
    for (const auto stride : strides) {
      for (const std::string& m : measures) {
        for (const auto& st : stats) {
          w.statistic[window_statistic_key(m, stride, st)] = number(tokens[k++]);
        }
      }
    }
    windows.push_back(std::move(w));
  }
  return windows;
}

}  // namespace

namespace detail {

SampleRecord parse_row(const std::vector<std::string>& fields,
                       const std::vector<std::string>& header,
                       const std::vector<slam::ParamDescription>& descriptions) {
  if (fields.size() != header.size()) {
    throw DseError("expected " + std::to_string(header.size()) + " fields, found " +
                   std::to_string(fields.size()));
  }
  SampleRecord r;
  for (std::size_t i = 0; i < header.size(); ++i) {
    const std::string& c = header[i];
    const std::string& f = fields[i];
    if (c == "id") r.point.id = parse_int(f, c);
    else if (c == "origin") r.point.origin = f;
    else if (c == "keep_every") r.point.keep_every = static_cast<int>(parse_int(f, c));
    else if (c == "ok") r.ok = parse_int(f, c) != 0;
    else if (c == "error") r.error = f;
    else if (c == "ate_m") r.ate_m = parse_double(f, c);
    else if (c == "time_per_frame_ms") r.time_per_frame_ms = parse_double(f, c);
    else if (c == "time_per_input_frame_ms") r.time_per_input_frame_ms = parse_double(f, c);
    else if (c == "memory_mb") r.memory_mb = parse_double(f, c);
    else if (c == "wall_per_frame_ms") r.wall_per_frame_ms = parse_double(f, c);
    else if (c == "cpu_s") r.cpu_s = parse_double(f, c);
    else if (c == "energy_j_per_frame") r.energy_j_per_frame = parse_double(f, c);
    else if (c == "frames_in") r.frames_in = parse_int(f, c);
    else if (c == "frames_processed") r.frames_processed = parse_int(f, c);
    else if (c == "frames_lost") r.frames_lost = parse_int(f, c);
    else if (c == "wall_s") r.wall_s = parse_double(f, c);
    else if (c == "keep_fraction") r.keep_fraction = parse_double(f, c);
    else if (c.rfind("windows:", 0) == 0) r.windows = parse_windows(f, c, header_measures(header));
    else if (c.rfind("param.", 0) == 0) {
      const std::string name = c.substr(6);
      const auto d = std::find_if(descriptions.begin(), descriptions.end(),
                                  [&](const slam::ParamDescription& x) { return x.name == name; });
      if (d == descriptions.end()) {
        throw DseError("column " + c + ": the pipeline has no parameter " + name);
      }
      r.point.params[name] = parse_value(f, *d);
    } else if (c.rfind("ms.", 0) == 0) {
      const std::size_t dot = c.rfind('.');
      const std::string measure = c.substr(3, dot - 3);
      const std::string stat = c.substr(dot + 1);
      SeriesStats& s = r.divergence[measure];
      const double v = parse_double(f, c);
      if (stat == "max") s.max = v;
      else if (stat == "mean") s.mean = v;
      else if (stat == "variance") s.variance = v;
      else if (stat == "p50") s.p50 = v;
      else if (stat == "p95") s.p95 = v;
      else if (stat == "p99") s.p99 = v;
      else throw DseError("unknown column " + c);
    } else {
      throw DseError("unknown column " + c);
    }
  }
  return r;
}

}  // namespace detail

std::string window_statistic_key(const std::string& measure, policies::DivergenceStride stride,
                                 const policies::StatisticSpec& spec) {
  std::string key = measure;
  if (stride != policies::DivergenceStride::kKept) key.append("@").append(policies::to_string(stride));
  return key.append("/").append(spec.name());
}

const std::vector<policies::DivergenceStride>& window_strides() {
  static const std::vector<policies::DivergenceStride> strides = {
      policies::DivergenceStride::kKept, policies::DivergenceStride::kConsecutive};
  return strides;
}

const std::vector<policies::StatisticSpec>& window_statistic_candidates() {
  static const std::vector<policies::StatisticSpec> candidates = [] {
    using policies::DivergenceStatistic;
    std::vector<policies::StatisticSpec> c;
    c.push_back({DivergenceStatistic::kRaw, 1, 1.0});
    for (const int w : {3, 5, 9}) {
      for (const double q : {0.5, 0.75, 1.0}) {
        c.push_back({DivergenceStatistic::kWindowQuantile, w, q});
      }
    }
    return c;
  }();
  return candidates;
}

std::vector<std::string> results_header(const std::vector<slam::ParamDescription>& descriptions,
                                        const std::vector<std::string>& measures) {
  std::vector<std::string> header = fixed_columns();
  for (const slam::ParamDescription& d : descriptions) header.push_back("param." + d.name);
  for (const std::string& m : measures) {
    for (const std::string& s : ms_stats()) header.push_back("ms." + m + "." + s);
  }
  header.emplace_back("keep_fraction");
  header.push_back(window_column());
  return header;
}

std::string format_results_row(const SampleRecord& r, const std::vector<std::string>& header) {
  std::string line;
  for (std::size_t i = 0; i < header.size(); ++i) {
    const std::string& c = header[i];
    std::string f;
    if (c == "id") f = std::to_string(r.point.id);
    else if (c == "origin") f = r.point.origin;
    else if (c == "keep_every") f = std::to_string(r.point.keep_every);
    else if (c == "ok") f = r.ok ? "1" : "0";
    else if (c == "error") f = r.error;
    else if (c == "ate_m") f = format_double(r.ate_m);
    else if (c == "time_per_frame_ms") f = format_double(r.time_per_frame_ms);
    else if (c == "time_per_input_frame_ms") f = format_double(r.time_per_input_frame_ms);
    else if (c == "memory_mb") f = format_double(r.memory_mb);
    else if (c == "wall_per_frame_ms") f = format_double(r.wall_per_frame_ms);
    else if (c == "cpu_s") f = format_double(r.cpu_s);
    else if (c == "energy_j_per_frame") f = format_double(r.energy_j_per_frame);
    else if (c == "frames_in") f = std::to_string(r.frames_in);
    else if (c == "frames_processed") f = std::to_string(r.frames_processed);
    else if (c == "frames_lost") f = std::to_string(r.frames_lost);
    else if (c == "wall_s") f = format_double(r.wall_s);
    else if (c == "keep_fraction") f = format_double(r.keep_fraction);
    else if (c.rfind("windows:", 0) == 0) {
      f = format_windows(r, header_measures(header), c);
    } else if (c.rfind("param.", 0) == 0) {
      const auto it = r.point.params.find(c.substr(6));
      if (it != r.point.params.end()) f = format_value(it->second);
    } else if (c.rfind("ms.", 0) == 0) {
      const std::size_t dot = c.rfind('.');
      const auto it = r.divergence.find(c.substr(3, dot - 3));
      if (it != r.divergence.end()) f = format_double(statistic(it->second, c.substr(dot + 1)));
    }
    if (i > 0) line += ',';
    line += quote(f);
  }
  return line;
}

SampleRecord parse_results_row(const std::string& line, const std::vector<std::string>& header,
                               const std::vector<slam::ParamDescription>& descriptions) {
  std::vector<std::string> fields;
  if (!split_csv(line, fields)) throw DseError("unterminated quote in a results row");
  return parse_row(fields, header, descriptions);
}

}  // namespace slamadapt::profiles
