// gate-eval's summary and its text outputs: results.csv and table.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "slamadapt/runtime/lab/gate_eval.hpp"
#include "slamadapt/base/output_file.hpp"

namespace slamadapt::runtime {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// %.Ng, "nan" for NaN (std::strtod reads it back).
std::string num(double v, int digits = 9) {
  if (std::isnan(v)) return "nan";
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, v);
  return buffer;
}

/// RFC 4180: quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + '"';
}

/// Table cells must not break the row.
std::string md_cell(std::string s) {
  for (char& c : s) {
    if (c == '|' || c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

std::string csv_line(const GateEvalRow& r) {
  std::string s;
  s += std::to_string(r.segment) + ',' + std::to_string(r.begin) + ',' + std::to_string(r.end) +
       ',' + csv_field(r.policy) + ',' + num(r.keep_fraction) + ',' + std::to_string(r.keep_every) +
       ',' + std::to_string(r.phase) + ',' + num(r.budget_factor) + ',' +
       num(r.budget_keep_fraction) + ',' + std::to_string(r.frames_in) + ',' +
       std::to_string(r.kept) + ',' + std::to_string(r.processed) + ',' + std::to_string(r.lost) +
       ',' + num(r.ate_rmse_m) + ',' + std::to_string(r.ate_pairs) + ',' + csv_field(r.ate_note) +
       ',' + num(r.slam_s, 6) + ',' + num(r.wall_s, 6);
  return s;
}

std::string range_text(std::int64_t begin, std::int64_t end) {
  return end < 0 ? "frames " + std::to_string(begin) + "–end"
                 : "frames " + std::to_string(begin) + "–" + std::to_string(end - 1);
}

std::string kept_range(std::uint64_t lo, std::uint64_t hi) {
  return lo == hi ? std::to_string(lo) : std::to_string(lo) + "–" + std::to_string(hi);
}

/// The median, min and max of the finite throttle ATEs of c's stream and keep fraction (left
/// unset when there are none).
void add_throttle_spread(GateEvalComparison& c, const std::vector<GateEvalRow>& rows) {
  std::vector<double> ates;
  for (const auto& r : rows) {
    if (r.is_throttle() && r.segment == c.segment && r.keep_fraction == c.keep_fraction &&
        std::isfinite(r.ate_rmse_m)) {
      ates.push_back(r.ate_rmse_m);
    }
  }
  if (ates.empty()) return;
  c.throttle_median_m = median_of(ates);
  c.throttle_min_m = *std::min_element(ates.begin(), ates.end());
  c.throttle_max_m = *std::max_element(ates.begin(), ates.end());
}

/// Adds gate row `r` to its gate's result in `c` (made on first sight): budget factor 1 is the
/// gate's own run, any other a nearby run whose ATE widens the nearby range.
void add_gate_run(GateEvalComparison& c, const GateEvalRow& r) {
  auto it = std::find_if(c.gates.begin(), c.gates.end(), [&r](const GateEvalGateResult& g) {
    return g.gate == r.policy;
  });
  if (it == c.gates.end()) {
    GateEvalGateResult g;
    g.gate = r.policy;
    c.gates.push_back(g);
    it = c.gates.end() - 1;
  }
  GateEvalGateResult& g = *it;
  if (r.budget_factor == 1.0) {
    g.ate_m = r.ate_rmse_m;
    g.kept = r.kept;
    return;
  }
  ++g.nearby_runs;
  if (!std::isfinite(r.ate_rmse_m)) {
    ++g.nearby_missing;
    return;
  }
  g.nearby_min_m =
      std::isnan(g.nearby_min_m) ? r.ate_rmse_m : std::min(g.nearby_min_m, r.ate_rmse_m);
  g.nearby_max_m =
      std::isnan(g.nearby_max_m) ? r.ate_rmse_m : std::max(g.nearby_max_m, r.ate_rmse_m);
}

}  // namespace

std::string format_ate_m(double v) {
  if (!std::isfinite(v)) return "–";
  // A synthetic stream's sub-millimetre ATE must not read 0.0006 against 0.0009.
  const int decimals = v > 0.0 ? std::clamp(2 - int(std::floor(std::log10(v))), 4, 9) : 4;
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

std::vector<GateEvalComparison> summarise_gate_eval(const std::vector<GateEvalRow>& rows) {
  std::vector<GateEvalComparison> out;
  // The every-frame row of each stream, found by segment.
  auto every_of = [&rows](int segment) -> const GateEvalRow* {
    for (const auto& r : rows) {
      if (r.is_every() && r.segment == segment) return &r;
    }
    return nullptr;
  };
  auto comparison_of = [&out, &every_of](const GateEvalRow& r) -> GateEvalComparison& {
    for (auto& c : out) {
      if (c.segment == r.segment && c.keep_fraction == r.keep_fraction) return c;
    }
    GateEvalComparison c;
    c.segment = r.segment;
    c.begin = r.begin;
    c.end = r.end;
    c.keep_fraction = r.keep_fraction;
    if (const GateEvalRow* e = every_of(r.segment)) {
      c.every_ate_m = e->ate_rmse_m;
      c.frames_in = e->frames_in;
    }
    out.push_back(c);
    return out.back();
  };

  // Throttle first: the gates' ratios need its median.
  for (const auto& r : rows) {
    if (!r.is_throttle()) continue;
    GateEvalComparison& c = comparison_of(r);
    c.keep_every = r.keep_every;
    c.throttle_kept_min = c.throttle_phases ? std::min(c.throttle_kept_min, r.kept) : r.kept;
    c.throttle_kept_max = c.throttle_phases ? std::max(c.throttle_kept_max, r.kept) : r.kept;
    ++c.throttle_phases;
    if (!std::isfinite(r.ate_rmse_m)) ++c.throttle_missing;
  }
  for (auto& c : out) add_throttle_spread(c, rows);
  for (const auto& r : rows) {
    if (!r.is_gate()) continue;
    add_gate_run(comparison_of(r), r);
  }
  for (auto& c : out) {
    for (auto& g : c.gates) {
      const bool known = std::isfinite(g.ate_m) && std::isfinite(c.throttle_median_m);
      g.ratio_to_throttle_median =
          known && c.throttle_median_m > 0.0 ? g.ate_m / c.throttle_median_m : kNaN;
      g.at_or_below_throttle_median = known && g.ate_m <= c.throttle_median_m;
      g.verdict = !known ? "n/a" : g.at_or_below_throttle_median ? "yes" : "no";
    }
  }
  return out;
}

// --- results.csv ------------------------------------------------------------------------------

GateEvalCsvWriter::GateEvalCsvWriter(std::string path) : path_(std::move(path)) {
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error(path_ + ": cannot open for writing");
  out_ << kGateEvalCsvHeader << '\n';
  out_.flush();
  if (!out_) throw std::runtime_error(path_ + ": write failed");
}

void GateEvalCsvWriter::write(const GateEvalRow& row) {
  out_ << csv_line(row) << '\n';
  out_.flush();
  if (!out_) throw std::runtime_error(path_ + ": write failed");
}

void GateEvalCsvWriter::close() {
  if (!out_.is_open()) return;
  out_.close();
  if (!out_) throw std::runtime_error(path_ + ": write failed (on close)");
}

void write_gate_eval_csv(const std::string& path, const std::vector<GateEvalRow>& rows) {
  GateEvalCsvWriter w(path);
  for (const auto& r : rows) w.write(r);
  w.close();
}

// --- table.md ---------------------------------------------------------------------------------

namespace {

/// One table row of gate `g` of comparison `c`: `lead` (the comparison's cells), then the gate's.
void write_gate_cells(std::ostringstream& md, const GateEvalComparison& c,
                      const GateEvalGateResult& g, const std::string& lead) {
  std::string ratio = "–";
  if (std::isfinite(g.ratio_to_throttle_median)) ratio = num(g.ratio_to_throttle_median, 3);
  std::string nearby = "–";
  if (std::isfinite(g.nearby_min_m)) {
    nearby = g.nearby_min_m == g.nearby_max_m
                 ? format_ate_m(g.nearby_min_m)
                 : format_ate_m(g.nearby_min_m) + "–" + format_ate_m(g.nearby_max_m);
  }
  if (g.nearby_missing > 0) {
    nearby += " (" + std::to_string(g.nearby_missing) + " of " + std::to_string(g.nearby_runs) +
              " without ATE)";
  }
  // The gate's kept count against the throttle's: an ATE bought with more frames is no win.
  std::string kept = std::to_string(g.kept);
  const double throttle_kept = 0.5 * double(c.throttle_kept_min + c.throttle_kept_max);
  if (c.throttle_phases > 0 && throttle_kept > 0.0) {
    kept += " (" + num(double(g.kept) / throttle_kept, 3) + "× throttle)";
  }
  md << lead << md_cell(g.gate) << " | " << format_ate_m(g.ate_m) << " | " << kept << " | "
     << ratio << " | " << nearby << " | " << g.verdict << " |\n";
}

}  // namespace

std::string gate_eval_table_markdown(const std::vector<GateEvalRow>& rows,
                                     const std::string& title) {
  const std::vector<GateEvalComparison> comparisons = summarise_gate_eval(rows);
  int segments = 0;
  std::vector<double> factors;
  for (const auto& r : rows) {
    segments = std::max(segments, r.segment);
    if (r.is_gate() && r.budget_factor != 1.0 &&
        std::find(factors.begin(), factors.end(), r.budget_factor) == factors.end()) {
      factors.push_back(r.budget_factor);
    }
  }
  std::string nearby_heading = "nearby budgets";
  if (!factors.empty()) {
    nearby_heading += " (F";
    for (std::size_t i = 0; i < factors.size(); ++i) {
      nearby_heading += (i ? ", ×" : " ×") + num(factors[i], 4);
    }
    nearby_heading += "): ATE range (m)";
  }

  std::ostringstream md;
  md << "# Gate evaluation: " << md_cell(title) << "\n\n";
  md << rows.size()
     << " runs of the runtime, offline (nothing dropped for lack of room; no backlog term in the "
        "budget), fixed full battery, one profile, no switching. ATE: RMSE after rigid alignment "
        "(TUM evaluate_ate) of the processed frames' poses. Throttle: keep frames P, P + K, ... "
        "(K = round(1/F)) at every phase P. A gate at budget F aims to keep F of the frames; its "
        "kept count says how many it did, and how many that is against the throttle. Verdict: "
        "the gate's ATE at F is at most the throttle's median over the phases.\n";

  int current_segment = -1;
  for (const auto& c : comparisons) {
    if (c.segment != current_segment) {
      current_segment = c.segment;
      md << "\n## "
         << (c.segment == 0
                 ? std::string("Whole stream")
                 : "Segment " + std::to_string(c.segment) + "/" + std::to_string(segments))
         << ": " << range_text(c.begin, c.end) << " (" << c.frames_in << " frames)\n\n";
      md << "| keep F | every-frame ATE (m) | throttle K | throttle ATE median [min, max] (m) | "
            "throttle kept | gate | gate ATE at F (m) | gate kept | gate / throttle median | "
         << nearby_heading << " | ≤ throttle median? |\n";
      md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    }
    std::string throttle = format_ate_m(c.throttle_median_m) + " [" +
                           format_ate_m(c.throttle_min_m) + ", " + format_ate_m(c.throttle_max_m) +
                           "]";
    if (c.throttle_missing > 0) {
      throttle += " (" + std::to_string(c.throttle_missing) + " of " +
                  std::to_string(c.throttle_phases) + " phases without ATE)";
    }
    const std::string lead = "| " + format_keep_fraction(c.keep_fraction) + " | " +
                             format_ate_m(c.every_ate_m) + " | " + std::to_string(c.keep_every) +
                             " | " + throttle + " | " +
                             kept_range(c.throttle_kept_min, c.throttle_kept_max) + " | ";
    if (c.gates.empty()) {
      md << lead << "– | – | – | – | – | – |\n";
      continue;
    }
    for (const auto& g : c.gates) write_gate_cells(md, c, g, lead);
  }

  bool any_missing = false;
  for (const auto& r : rows) {
    if (std::isfinite(r.ate_rmse_m)) continue;
    if (!any_missing) md << "\n## Runs without an ATE\n\n";
    any_missing = true;
    md << "- " << md_cell(describe(r, segments)) << ": " << md_cell(r.ate_note) << "\n";
  }
  return md.str();
}

void write_gate_eval_table(const std::string& path,
                           const std::vector<GateEvalRow>& rows,
                           const std::string& title) {
  write_file_atomically(path, gate_eval_table_markdown(rows, title));
}

GateEvalPaths GateEvalPaths::in(const std::string& dir) {
  GateEvalPaths p;
  p.dir = dir;
  p.results_csv = dir + "/results.csv";
  p.table_md = dir + "/table.md";
  p.plot_png = dir + "/plot.png";
  return p;
}

}  // namespace slamadapt::runtime
