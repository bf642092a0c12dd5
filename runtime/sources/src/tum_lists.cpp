// TUM list files and associate.py's association rule.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <tuple>

#include "slamadapt/base/input_file.hpp"
#include "slamadapt/runtime/sources/source.hpp"
#include "slamadapt/runtime/sources/tum.hpp"

namespace slamadapt::runtime {
namespace {

// Splits like associate.py: commas and tabs count as spaces, empty tokens are dropped.
void split_fields(const std::string& line, std::vector<std::string>& out) {
  out.clear();
  std::string token;
  for (const char c : line) {
    if (c == ' ' || c == '\t' || c == ',' || c == '\r') {
      if (!token.empty()) out.push_back(std::move(token));
      token.clear();
    } else {
      token.push_back(c);
    }
  }
  if (!token.empty()) out.push_back(std::move(token));
}

bool parse_double(const std::string& s, double& value) {
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, value);
  return ec == std::errc() && ptr == end && std::isfinite(value);
}

}  // namespace

std::vector<TumListEntry> read_tum_list(const std::filesystem::path& path,
                                        const TumListReadOptions& options,
                                        std::vector<std::string>* warnings) {
  std::string text;
  if (const std::string why = read_input_file(path, kMaxTextFileBytes, text); !why.empty()) {
    throw SourceError(path.string() + ": cannot open list file: it " + why);
  }
  std::istringstream in(std::move(text));
  std::vector<TumListEntry> entries;
  std::vector<std::string> tokens;
  std::string line;
  int line_no = 0;
  const auto bad_line = [&](const std::string& what) {
    const std::string message = path.string() + ":" + std::to_string(line_no) + ": " + what;
    if (!options.skip_bad_lines) throw SourceError(message);
    if (warnings != nullptr) warnings->push_back(message + " (line skipped)");
  };
  while (std::getline(in, line)) {
    ++line_no;
    split_fields(line, tokens);
    if (tokens.empty() || tokens.front().front() == '#') continue;
    TumListEntry entry;
    if (!parse_double(tokens.front(), entry.t_s)) {
      bad_line("malformed line: timestamp '" + tokens.front() + "' is not a number");
      continue;
    }
    const int n_fields = int(tokens.size()) - 1;
    if (options.expected_fields > 0 ? n_fields != options.expected_fields : n_fields < 1) {
      bad_line("malformed line: expected timestamp and " +
               (options.expected_fields > 0 ? std::to_string(options.expected_fields)
                                            : std::string("at least 1")) +
               " field(s), found " + std::to_string(n_fields));
      continue;
    }
    if (!entries.empty() && entry.t_s <= entries.back().t_s) {
      std::ostringstream what;
      what.precision(17);
      what << "timestamps out of order: " << tokens.front() << " is not after "
           << entries.back().t_s << " (line " << entries.back().line << ")";
      bad_line(what.str());
      continue;
    }
    entry.fields.assign(tokens.begin() + 1, tokens.end());
    entry.line = line_no;
    entries.push_back(std::move(entry));
  }
  if (in.bad()) throw SourceError(path.string() + ": read error");
  return entries;
}

std::vector<std::pair<std::size_t, std::size_t>> associate_timestamps(const std::vector<double>& a,
                                                                      const std::vector<double>& b,
                                                                      double max_difference_s) {
  // Candidates: for every a, the b within the window, found by binary search on b sorted.
  std::vector<std::size_t> b_order(b.size());
  for (std::size_t j = 0; j < b.size(); ++j) b_order[j] = j;
  std::sort(b_order.begin(), b_order.end(), [&](std::size_t x, std::size_t y) { return b[x] < b[y]; });
  std::vector<double> b_sorted(b.size());
  for (std::size_t j = 0; j < b.size(); ++j) b_sorted[j] = b[b_order[j]];

  struct Candidate {
    double diff;
    std::size_t i, j;
  };
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < a.size(); ++i) {
    auto it = std::lower_bound(b_sorted.begin(), b_sorted.end(), a[i] - max_difference_s);
    for (; it != b_sorted.end() && *it <= a[i] + max_difference_s; ++it) {
      const double diff = std::abs(a[i] - *it);
      if (diff < max_difference_s) {
        candidates.push_back({diff, i, b_order[std::size_t(it - b_sorted.begin())]});
      }
    }
  }
  // associate.py sorts the tuples (diff, a, b): by difference, then by the stamps themselves.
  std::sort(candidates.begin(), candidates.end(), [&](const Candidate& x, const Candidate& y) {
    return std::tie(x.diff, a[x.i], b[x.j]) < std::tie(y.diff, a[y.i], b[y.j]);
  });
  std::vector<bool> a_used(a.size(), false), b_used(b.size(), false);
  std::vector<std::pair<std::size_t, std::size_t>> matches;
  for (const Candidate& c : candidates) {
    if (a_used[c.i] || b_used[c.j]) continue;
    a_used[c.i] = b_used[c.j] = true;
    matches.emplace_back(c.i, c.j);
  }
  std::sort(matches.begin(), matches.end(), [&](const auto& x, const auto& y) {
    return std::tie(a[x.first], b[x.second]) < std::tie(a[y.first], b[y.second]);
  });
  return matches;
}

Eigen::Isometry3d tum_pose(double tx, double ty, double tz, double qx, double qy, double qz,
                           double qw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(tx, ty, tz);
  return T;
}

}  // namespace slamadapt::runtime
