// `slamadapt gate-eval SOURCE -o DIR`: does the frame gate lose less accuracy than keeping 1 frame
// in K? Every throttle phase, each gate at the budget and nearby, every frame; one Runtime run per
// row (runtime/lab/include/slamadapt/runtime/lab/gate_eval.hpp). Writes DIR/results.csv (row by
// row, as the runs finish), DIR/table.md and DIR/plot.png, and prints the table.
//
//   slamadapt gate-eval tum:/data/fr1_rpy --keep 1/2,1/3 --segments 3 -o eval1
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "number_option.hpp"
#include "slamadapt/runtime/lab/gate_eval.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/params.hpp"

namespace slamadapt::cli {
namespace {

namespace fs = std::filesystem;

std::string join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ",") + i;
  return s;
}

std::string join_fractions(const std::vector<double>& values) {
  std::vector<std::string> items;
  for (const double v : values) items.push_back(runtime::format_keep_fraction(v));
  return join(items);
}

struct GateEvalArgs {
  runtime::GateEvalOptions defaults;  // not const: clang 14 then cannot default-construct the struct
  std::string source;
  std::string keep = join_fractions(defaults.keep_fractions);
  std::string gates = join(defaults.gates);
  std::string nearby = join_fractions(defaults.nearby_factors);
  int segments = defaults.segments;
  std::int64_t max_frames = 0;
  std::string pipeline = defaults.pipeline;
  std::vector<std::string> set;
  std::string out;
};

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) items.push_back(item);
  return items;
}

/// "0.25" or "1/4", each part read by the strict parser.
double parse_fraction(const std::string& text, const std::string& what) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return parse_number(text, what);
  const double numerator = parse_number(text.substr(0, slash), what + " numerator");
  const double denominator =
      parse_number(text.substr(slash + 1), what + " denominator", NumberRule{0.0, 1e300, true});
  return numerator / denominator;
}

/// A comma-separated list of numbers (or a/b fractions); "" or "none" is the empty list when
/// `allow_empty`.
std::vector<double> parse_numbers(const std::string& text, const char* option, bool allow_empty) {
  std::vector<double> values;
  if (text.empty() || text == "none") {
    if (allow_empty) return values;
    throw std::invalid_argument(std::string(option) + ": empty list");
  }
  for (const std::string& item : split(text)) {
    values.push_back(parse_fraction(item, std::string(option) + " '" + text + "' (e.g. 0.5,1/3): item"));
  }
  return values;
}

void run(const GateEvalArgs& a) {
  runtime::GateEvalOptions o;
  o.source = a.source;
  o.keep_fractions = parse_numbers(a.keep, "--keep", false);
  for (const double f : o.keep_fractions) {
    if (!(f > 0.0 && f <= 1.0)) {
      throw std::invalid_argument("--keep '" + a.keep + "': " + runtime::format_keep_fraction(f) +
                                  " is outside (0, 1]");
    }
  }
  o.nearby_factors = parse_numbers(a.nearby, "--nearby", true);
  for (const double f : o.nearby_factors) {
    if (!(f > 0.0) || f == 1.0) {
      char value[32];
      std::snprintf(value, sizeof value, "%g", f);
      throw std::invalid_argument("--nearby '" + a.nearby + "': " + value +
                                  " must be > 0 and not 1 (the budget itself is always run)");
    }
  }
  o.gates.clear();
  if (a.gates != "none") {
    for (const std::string& g : split(a.gates)) {
      try {
        runtime::check_budget_gate_spec(g);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("--gates: ") + e.what());
      }
      o.gates.push_back(g);
    }
  }
  if (a.segments < 1) throw std::invalid_argument("--segments: must be >= 1");
  o.segments = a.segments;
  if (a.max_frames < 0) throw std::invalid_argument("--max-frames: must be >= 1 (0 = all)");
  if (a.max_frames > 0) o.max_frames = a.max_frames;
  o.pipeline = a.pipeline;
  if (!a.set.empty()) {
    const auto descriptions = slam::make_pipeline(a.pipeline)->describe_params();
    for (const auto& assignment : a.set) {
      const auto [name, value] = slam::parse_param_assignment(descriptions, assignment);
      o.params[name] = value;
    }
  }
  o.validate();

  fs::create_directories(a.out);
  const runtime::GateEvalPaths paths = runtime::GateEvalPaths::in(a.out);
  runtime::GateEvalCsvWriter csv(paths.results_csv);
  o.progress = [&csv, &o](std::size_t run, std::size_t runs, const runtime::GateEvalRow& row) {
    csv.write(row);
    const std::string ate = std::isfinite(row.ate_rmse_m)
                                ? runtime::format_ate_m(row.ate_rmse_m) + " m"
                                : "n/a (" + row.ate_note + ")";
    std::fprintf(stderr,
                 "[%zu/%zu] %s: ATE %s, %llu kept, %.1f s\n",
                 run,
                 runs,
                 runtime::describe(row, o.segments).c_str(),
                 ate.c_str(),
                 static_cast<unsigned long long>(row.kept),
                 row.wall_s);
  };
  const std::vector<runtime::GateEvalRow> rows = runtime::run_gate_eval(o);
  csv.close();

  std::string title = a.source + " (" + a.pipeline;
  if (!o.params.empty()) title += ": " + slam::format_params(o.params);
  title += ")";
  runtime::write_gate_eval_table(paths.table_md, rows, title);
  runtime::write_gate_eval_plot(paths.plot_png, rows, title);
  std::cout << paths.table_md << "\n\n" << runtime::gate_eval_table_markdown(rows, title);
  std::cout.flush();
  if (!std::cout) throw std::runtime_error("stdout: write failed");
}

}  // namespace

void add_gate_eval_command(CLI::App& app) {
  auto args = std::make_shared<GateEvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "gate-eval",
      "Judge the frame gate against keeping 1 frame in K: every throttle phase, each gate at the "
      "budget and at nearby budgets, and every frame; one offline runtime run per row. Writes "
      "results.csv, table.md and plot.png to --out and prints the table");
  cmd->add_option(
         "source", args->source, "Frame source: tum:PATH, icl:PATH, synthetic:PRESET?frames=N, ...")
      ->required();
  cmd->add_option(
         "--keep",
         args->keep,
         "Keep fractions F in (0, 1], comma-separated, decimals or a/b; the throttle keeps "
         "1 in round(1/F) frames")
      ->capture_default_str();
  cmd->add_option(
         "--gates", args->gates, "Gate specs budget:MEASURE[+MEASURE...], comma-separated, or none")
      ->capture_default_str();
  cmd->add_option("--nearby",
                  args->nearby,
                  "Nearby budgets of each gate, as factors of F, comma-separated, or none")
      ->capture_default_str();
  add_number(cmd, "--segments", args->segments, NumberRule::integer_from(0),
             "Also evaluate N equal consecutive parts of the stream, each as its own stream");
  add_number(cmd, "--max-frames", args->max_frames, NumberRule::integer_from(0),
             "Use only the first N frames (0 = all)");
  cmd->add_option("--pipeline", args->pipeline, "SLAM pipeline name")->capture_default_str();
  cmd->add_option("--set",
                  args->set,
                  "Pipeline parameter over its defaults, NAME=VALUE (repeatable; see `slamadapt "
                  "run --help` and docs/slam.md)");
  cmd->add_option("-o,--out", args->out, "Folder for results.csv, table.md and plot.png")
      ->required();
  cmd->callback([args] { run(*args); });
}

}  // namespace slamadapt::cli
