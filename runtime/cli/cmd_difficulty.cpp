// `slamadapt difficulty SOURCE`: how hard a sequence is for SLAM, as statistics of information
// divergence (the paper's Table I: max, mean, variance; plus p50/p95/p99) for every divergence
// measure, between consecutive frames and at frame skips. See docs/difficulty.md.
//
//   slamadapt difficulty tum:/data/fr1_rpy [--skips 1,2,4,8] [-o F] [--csv F] [--json F] [--max-frames N]
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "number_option.hpp"
#include "slamadapt/runtime/lab/difficulty.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/base/output_file.hpp"

namespace slamadapt::cli {
namespace {

struct DifficultyArgs {
  std::string source;
  std::string skips = "1,2,4,8";
  std::string out;
  std::string csv;
  std::string json;
  std::int64_t max_frames = 0;
};

std::vector<int> parse_skips(const std::string& text) {
  std::vector<int> skips;
  std::stringstream ss(text);
  std::string item;
  const std::string what = "--skips '" + text + "': item";
  while (std::getline(ss, item, ',')) {
    skips.push_back(int(parse_integer(item, what, NumberRule::integer_in(1, 1 << 20))));
  }
  if (skips.empty()) throw std::invalid_argument("--skips: empty list (expected e.g. 1,2,4,8)");
  return skips;
}

void run(const DifficultyArgs& args) {
  runtime::DifficultyOptions options;
  options.skips = parse_skips(args.skips);
  if (args.max_frames > 0) options.max_frames = args.max_frames;
  options.validate();
  runtime::SourceOptions source_options;
  source_options.load_colour = false;
  std::unique_ptr<runtime::FrameSource> source = runtime::open_source(args.source, source_options);
  const runtime::DifficultyReport report =
      runtime::compute_difficulty(*source, args.source, options);
  if (args.out.empty()) {
    std::cout << runtime::format_difficulty_table(report);
  } else {
    write_file_atomically(args.out, runtime::format_difficulty_table(report));
  }
  if (!args.csv.empty()) write_file_atomically(args.csv, runtime::format_difficulty_csv(report));
  if (!args.json.empty()) write_file_atomically(args.json, runtime::format_difficulty_json(report));
}

}  // namespace

void add_difficulty_command(CLI::App& app) {
  auto args = std::make_shared<DifficultyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "difficulty",
      "Dataset difficulty: max/mean/variance/percentiles of every divergence measure, for "
      "consecutive frames and frame skips (Table I of the paper)");
  cmd->add_option("source", args->source, "source string, e.g. tum:PATH or synthetic:handheld")
      ->required();
  cmd->add_option("--skips", args->skips, "frame skips k, comparing frame t with t-k");
  cmd->add_option("-o,--out", args->out, "write the table here instead of stdout")
      ->default_str("stdout");
  cmd->add_option("--csv", args->csv, "also write the table as CSV to this file");
  cmd->add_option("--json", args->json, "also write the table as JSON to this file");
  add_number(cmd, "--max-frames", args->max_frames, NumberRule::integer_from(0),
             "use only the first N frames (0 = all)");
  cmd->callback([args] { run(*args); });
}

}  // namespace slamadapt::cli
