// The DSE results file: CSV, one row per finished sample, append-only (an interrupted run resumes
// from it), merged across shards. The row codec is in results_row.cpp.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "results_row.hpp"
#include "slamadapt/base/input_file.hpp"
#include "slamadapt/profiles/dse.hpp"

namespace slamadapt::profiles {

namespace {

using detail::fixed_columns;
using detail::join_header;
using detail::parse_int;
using detail::parse_row;
using detail::split_csv;

std::vector<std::string> read_lines(const std::filesystem::path& path, std::string& raw) {
  if (const std::string why = read_input_file(path, kMaxTextFileBytes, raw); !why.empty()) {
    throw DseError(path.string() + ": cannot read the results file: it " + why);
  }
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < raw.size()) {
    const std::size_t end = raw.find('\n', start);
    if (end == std::string::npos) break;  // an incomplete last line is not a row
    lines.push_back(raw.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

}  // namespace

ResultsFile::ResultsFile(std::filesystem::path path,
                         const std::vector<slam::ParamDescription>& descriptions,
                         const std::vector<std::string>& measures)
    : path_(std::move(path)),
      descriptions_(descriptions),
      header_(results_header(descriptions, measures)) {
  std::error_code ec;
  if (std::filesystem::exists(path_, ec) && std::filesystem::file_size(path_, ec) > 0) {
    std::string raw;
    const std::vector<std::string> lines = read_lines(path_, raw);
    if (lines.empty() || lines.front() != join_header(header_)) {
      throw DseError(path_.string() +
                     ": existing results file has a different header (another pipeline, space or "
                     "divergence measures); use another --out folder or remove the file");
    }
    std::vector<std::string> fields;
    for (std::size_t i = 1; i < lines.size(); ++i) {
      if (!split_csv(lines[i], fields)) {
        throw DseError(path_.string() + ":" + std::to_string(i + 1) + ": unterminated quote");
      }
      try {
        records_.push_back(parse_row(fields, header_, descriptions_));
      } catch (const DseError& e) {
        throw DseError(path_.string() + ":" + std::to_string(i + 1) + ": " + e.what());
      }
    }
    // Cut off an incomplete last line (a run killed in the middle of a write).
    std::size_t complete = 0;
    for (const std::string& l : lines) complete += l.size() + 1;
    if (complete < raw.size()) std::filesystem::resize_file(path_, complete);
  } else {
    std::FILE* f = std::fopen(path_.string().c_str(), "w");
    if (f == nullptr) throw DseError(path_.string() + ": cannot create the results file");
    const std::string line = join_header(header_) + "\n";
    const bool ok = std::fputs(line.c_str(), f) >= 0 && std::fflush(f) == 0;
    std::fclose(f);
    if (!ok) throw DseError(path_.string() + ": cannot write the results file");
  }
}

bool ResultsFile::has(std::int64_t id) const {
  return std::any_of(records_.begin(), records_.end(),
                     [id](const SampleRecord& r) { return r.point.id == id; });
}

void ResultsFile::append(const SampleRecord& record) {
  const std::string line = format_results_row(record, header_) + "\n";
  std::FILE* f = std::fopen(path_.string().c_str(), "a");
  if (f == nullptr) throw DseError(path_.string() + ": cannot append to the results file");
  // One write call per row, then flush: an interruption leaves at most one incomplete line.
  const bool ok = std::fwrite(line.data(), 1, line.size(), f) == line.size() && std::fflush(f) == 0;
  std::fclose(f);
  if (!ok) throw DseError(path_.string() + ": cannot append to the results file");
  records_.push_back(record);
}

std::vector<SampleRecord> read_results(const std::filesystem::path& path,
                                       const std::vector<slam::ParamDescription>& descriptions) {
  std::string raw;
  const std::vector<std::string> lines = read_lines(path, raw);
  if (lines.empty()) throw DseError(path.string() + ": empty results file (no header)");
  std::vector<std::string> header;
  split_csv(lines.front(), header);
  if (header.size() < fixed_columns().size() ||
      !std::equal(fixed_columns().begin(), fixed_columns().end(), header.begin())) {
    throw DseError(path.string() + ":1: not a slamadapt DSE results file (header starts with '" +
                   lines.front().substr(0, 40) + "')");
  }
  std::vector<SampleRecord> records;
  std::vector<std::string> fields;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    try {
      if (!split_csv(lines[i], fields)) throw DseError("unterminated quote");
      records.push_back(parse_row(fields, header, descriptions));
    } catch (const DseError& e) {
      throw DseError(path.string() + ":" + std::to_string(i + 1) + ": " + e.what());
    }
  }
  return records;
}

std::size_t merge_results(const std::vector<std::filesystem::path>& inputs,
                          const std::filesystem::path& out) {
  if (inputs.empty()) throw DseError("merge: no input results files");
  std::string header;
  std::map<std::int64_t, std::pair<std::string, std::string>> rows;  // id -> (line, where)
  std::vector<std::string> fields;
  for (const std::filesystem::path& in : inputs) {
    std::string raw;
    const std::vector<std::string> lines = read_lines(in, raw);
    if (lines.empty()) throw DseError(in.string() + ": empty results file (no header)");
    if (header.empty()) {
      header = lines.front();
      if (header.rfind("id,origin,", 0) != 0) {
        throw DseError(in.string() + ":1: not a slamadapt DSE results file");
      }
    } else if (lines.front() != header) {
      throw DseError(in.string() + ":1: header differs from " + inputs.front().string() +
                     " (results of different spaces or pipelines cannot be merged)");
    }
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const std::string where = in.string() + ":" + std::to_string(i + 1);
      if (!split_csv(lines[i], fields) || fields.empty()) {
        throw DseError(where + ": malformed row");
      }
      std::int64_t id = 0;
      try {
        id = parse_int(fields.front(), "id");
      } catch (const DseError& e) {
        throw DseError(where + ": " + e.what());
      }
      const auto [it, inserted] = rows.emplace(id, std::make_pair(lines[i], where));
      if (!inserted && it->second.first != lines[i]) {
        throw DseError(where + ": sample id " + std::to_string(id) + " also in " +
                       it->second.second + " with different results");
      }
    }
  }
  std::ofstream o(out, std::ios::binary | std::ios::trunc);
  if (!o) throw DseError(out.string() + ": cannot write the merged results file");
  o << header << "\n";
  for (const auto& [id, row] : rows) o << row.first << "\n";
  o.flush();
  if (!o) throw DseError(out.string() + ": cannot write the merged results file");
  return rows.size();
}

}  // namespace slamadapt::profiles
