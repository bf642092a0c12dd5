// `slamadapt dse` (design space exploration: resumable samples.csv, the Pareto front as a profile
// file, plots, report) and `dse-merge`, `dse-report`, `dse-hv`, the internal `dse-worker`. The
// flags are in dse_options.cpp; usage and file formats in docs/dse.md.
#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "dse_args.hpp"
#include "number_option.hpp"
#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/profiles/dse_front.hpp"
#include "slamadapt/profiles/profile_file.hpp"
#include "slamadapt/runtime/core/run_request.hpp"
#include "slamadapt/runtime/lab/dse_runner.hpp"
#include "slamadapt/runtime/sources/energy_meter.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/base/output_file.hpp"

namespace slamadapt::cli {
namespace {

namespace fs = std::filesystem;
using profiles::DseError;

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

std::vector<std::string> measures_in(const std::vector<profiles::SampleRecord>& records) {
  std::vector<std::string> names;
  for (const auto& r : records) {
    for (const auto& [name, stats] : r.divergence) {
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
  return names;
}

/// Front (profile file), plots and report from the records.
policies::StatisticSpec window_spec(const OutputArgs& args) {
  const auto spec = policies::StatisticSpec::parse(args.window_statistic);
  if (!spec) {
    throw DseError("--window-statistic '" + args.window_statistic +
                   "': expected raw or qQwN (quantile Q of the last N kept frames), e.g. q0.75w5");
  }
  return *spec;
}

policies::DivergenceStride window_stride(const OutputArgs& args) {
  const auto stride = policies::parse_divergence_stride(args.window_stride);
  if (!stride) {
    throw DseError("--window-stride '" + args.window_stride + "': expected kept or consecutive");
  }
  return *stride;
}

profiles::WindowTarget window_target(const OutputArgs& args) {
  return profiles::WindowTarget{args.window_target_m, args.window_target_deg};
}

/// `text` with every absolute path cut to its last component ("tum:/home/me/data/fr1" ->
/// "tum:.../fr1"): a front names its data and command, never the machine it was made on.
std::string without_machine_paths(const std::string& text) {
  static const std::regex absolute(R"((^|[\s:=,'"(])/(?:[^\s,?&'"()]*/)*([^\s,?&'"()/]*))");
  return std::regex_replace(text, absolute, "$1.../$2");
}

void write_outputs(const std::vector<profiles::SampleRecord>& records, const OutputArgs& args,
                   profiles::Provenance provenance, const fs::path& out,
                   const std::vector<slam::ParamDescription>& descriptions) {
  provenance.dataset = without_machine_paths(provenance.dataset);
  provenance.method = without_machine_paths(provenance.method);
  provenance.command = without_machine_paths(provenance.command);
  const std::vector<profiles::Objective> objectives = profiles::parse_objectives(args.objectives);
  std::vector<std::string> measures = runtime::dse_measure_names(
      runtime::SampleRunOptions::all_divergence_measures());
  const std::vector<std::string> present = measures_in(records);
  std::erase_if(measures, [&](const std::string& m) {
    return std::find(present.begin(), present.end(), m) == present.end();
  });
  const std::string report = runtime::dse_report(records, objectives, measures) +
                             runtime::dse_window_report(records, measures, window_target(args),
                                                        args.window_s);
  write_file_atomically((out / "report.md").string(), report);
  std::cout << report;
  runtime::plot_ate_vs_time(records, objectives, (out / "fig6_ate_vs_time.png").string(),
                            "ATE vs time per frame: " + provenance.dataset);
  runtime::plot_ate_vs_divergence(records, measures, "max",
                                  (out / "fig3_ate_vs_divergence_max.png").string(),
                                  "ATE vs max divergence across drop rates (default config): " +
                                      provenance.dataset);
  runtime::plot_ate_vs_divergence(records, measures, "p95",
                                  (out / "fig3_ate_vs_divergence_p95.png").string(),
                                  "ATE vs p95 divergence across drop rates (default config): " +
                                      provenance.dataset);
  profiles::FrontOptions front;
  front.pipeline = args.pipeline;
  front.objectives = objectives;
  front.statistic = args.bound_statistic;
  front.intensity_measure = args.bound_intensity;
  front.depth_measure = args.bound_depth;
  front.window_statistic = window_spec(args);
  front.stride = window_stride(args);
  front.bound_quantile = args.bound_quantile;
  front.window_s = args.window_s;
  front.target = window_target(args);
  front.provenance = provenance;
  bool any_ok = false;
  for (const auto& r : records) any_ok = any_ok || r.ok;
  if (!any_ok) {
    std::cerr << "slamadapt dse: no sample succeeded: no front written (see " << out.string()
              << "/samples.csv, column error)\n";
    return;
  }
  profiles::ProfileFile file = profiles::front_profile_file(records, front);
  // A front runs as it was measured: with the gate its samples ran under (the space's; for
  // fixed-rate dropping the budget gate at each profile's keep fraction, the runtime's nearest
  // equivalent) and the switch cost of its objectives.
  file.run.gate = args.gate.empty() ? "budget" : args.gate;
  file.run.switch_cost = args.objectives.find("energy") != std::string::npos ? "energy" : "time";
  file.camera = args.camera;
  file.difficulty = args.difficulty;
  // What the runtime will load must load: validate what we write against the pipeline.
  const profiles::PipelineInfo info{args.pipeline, descriptions};
  const profiles::LoadResult check =
      profiles::parse_profile_text(profiles::write_profile_text(file), "front.yaml", &info);
  if (!check.ok()) throw std::runtime_error("the front does not validate:\n" + check.report());
  profiles::write_profile_file((out / "front.yaml").string(), file);
  std::cerr << "front: " << file.profiles.size() << " profiles -> " << (out / "front.yaml").string()
            << "\n";
}

std::string canonical_command(const DseArgs& a) {
  std::ostringstream c;
  c << "slamadapt dse --space " << a.space << " --source " << a.source << " --budget " << a.budget
    << " --sampler " << a.sampler << " --seed " << a.seed << " --objectives "
    << a.output.objectives << " --workers " << a.workers << " --shard " << a.shard;
  if (a.max_frames > 0) c << " --max-frames " << a.max_frames;
  if (!a.reference.empty()) c << " --reference " << a.reference;
  c << " --bound-statistic " << a.output.bound_statistic << " --bound-intensity "
    << a.output.bound_intensity;
  if (a.output.bound_statistic == "window") {
    c << " --window-statistic " << a.output.window_statistic << " --window-stride "
      << a.output.window_stride << " --bound-quantile "
      << a.output.bound_quantile << " --window-target-m " << a.output.window_target_m
      << " --window-target-deg " << a.output.window_target_deg;
  }
  c << " --window-s " << a.output.window_s << " --cpu-power-w " << a.cpu_power_w << " --time-clock "
    << a.time_clock << " --out " << a.out;
  return c.str();
}

/// The run's options from the arguments, each checked (throws DseError naming the flag).
runtime::DseOptions checked_dse_options(const DseArgs& a) {
  const std::vector<profiles::Objective> objectives = profiles::parse_objectives(a.output.objectives);
  runtime::DseOptions options;
  options.budget = a.budget;
  options.workers = a.workers;
  options.shard = profiles::Shard::parse(a.shard);
  options.sampler.kind = profiles::parse_sampler(a.sampler);
  options.sampler.seed = a.seed;
  options.sampler.objectives = objectives;
  options.sampler.initial_fraction = a.initial_fraction;
  options.sampler.step = a.step;
  options.run.pipeline = a.output.pipeline;
  options.run.cpu_power_w = a.cpu_power_w;
  options.run.max_lost_fraction = a.max_lost_fraction;
  if (a.time_clock != "cpu" && a.time_clock != "wall") {
    throw DseError("--time-clock must be cpu or wall (got '" + a.time_clock + "')");
  }
  options.run.time_clock =
      a.time_clock == "cpu" ? runtime::SampleRunOptions::Clock::kCpu : runtime::SampleRunOptions::Clock::kWall;
  options.sample_timeout_s = a.sample_timeout_s;
  options.progress = !a.no_progress;
  options.time_budget_s = a.time_budget_s;
  if (a.max_frames > 0) options.max_frames = a.max_frames;
  if (a.max_frames < 0) throw DseError("--max-frames must be >= 0");
  if (!a.in_process) {
    options.worker_command = {fs::read_symlink("/proc/self/exe").string(), "dse-worker"};
  } else if (a.workers != 1) {
    throw DseError("--in-process runs one sample at a time: use --workers 1");
  }
  options.validate();
  return options;
}

/// The front's options must hold before any sample runs, and the bound's measures must be among
/// the `measures` the samples record.
void check_front_options(const OutputArgs& o, const std::vector<std::string>& measures) {
  profiles::FrontOptions probe;
  probe.pipeline = o.pipeline;
  probe.statistic = o.bound_statistic;
  probe.window_statistic = window_spec(o);
  probe.stride = window_stride(o);
  probe.bound_quantile = o.bound_quantile;
  probe.window_s = o.window_s;
  probe.target = window_target(o);
  probe.validate();
  for (const std::string& m : {o.bound_intensity, o.bound_depth}) {
    if (std::find(measures.begin(), measures.end(), m) == measures.end()) {
      throw DseError("--bound-intensity/--bound-depth: unknown measure '" + m + "'");
    }
  }
}

/// How the samples were made, for the front's provenance: dataset, method (sampler, drop rates,
/// objectives, MS bound, energy source), date and the canonical command.
profiles::Provenance dse_provenance(const DseArgs& a, const profiles::ParamSpace& space,
                                    const std::string& description) {
  profiles::Provenance provenance;
  provenance.dataset = a.source + " (" + description +
                       (a.max_frames > 0 ? ", first " + std::to_string(a.max_frames) + " frames"
                                         : std::string()) +
                       ")";
  std::ostringstream method;
  method << "slamadapt dse: sampler " << a.sampler << ", budget " << a.budget << " (shard "
         << a.shard << "), seed " << a.seed << ", drop rates keep_every [";
  for (std::size_t i = 0; i < space.keep_every.size(); ++i) {
    method << (i ? ", " : "") << space.keep_every[i];
  }
  method << "], "
         << (space.gate.empty() ? std::string("fixed-rate dropping")
                                : "the runtime's gate " + space.gate + " at keep fraction 1/k")
         << ", objectives " << a.output.objectives << " (time = " << a.time_clock
         << " time per frame)" << ", MS bound ";
  if (a.output.bound_statistic == "window") {
    method << "from " << a.output.window_s << " s windows: the " << a.output.bound_quantile
           << " quantile over the windows tracked (RPE <= " << a.output.window_target_m
           << " m and " << a.output.window_target_deg << " deg, no loss) of the largest "
           << a.output.window_statistic << " statistic at stride " << a.output.window_stride;
  } else {
    method << a.output.bound_statistic;
  }
  method << " of " << a.output.bound_intensity << "/" << a.output.bound_depth << ", energy ";
  // The workers run on this machine: what this process can read, they can.
  std::string why_modelled;
  const bool rapl = runtime::RaplEnergyMeter::open(runtime::kPowercapRoot, &why_modelled) != nullptr;
  if (rapl) {
    method << "measured by the RAPL package counters";
  } else {
    method << "modelled as CPU-seconds x " << a.cpu_power_w << " W (no RAPL: " << why_modelled
           << ")";
  }
  provenance.method = method.str();
  provenance.energy_source = rapl ? runtime::kEnergySourceRapl : runtime::kEnergySourceModelled;
  provenance.date = utc_now();
  provenance.command = canonical_command(a);
  return provenance;
}

}  // namespace

void run_dse_command(const DseArgs& given) {
  DseArgs a = given;
  OutputArgs output = a.output;
  // Everything that can be wrong is checked before any sample runs (and before a reference run).
  runtime::DseOptions options = checked_dse_options(a);
  const std::vector<std::string> measures = runtime::dse_measure_names(options.run.divergence);
  check_front_options(a.output, measures);
  const auto pipeline = slam::make_pipeline(a.output.pipeline);
  const auto descriptions = pipeline->describe_params();
  const profiles::ParamSpace space =
      profiles::load_param_space(a.space, descriptions, pipeline->name());
  options.run.gate = space.gate;
  output.gate = space.gate;
  options.run.window_s = a.output.window_s;
  options.validate();
  const std::string reference = apply_reference(a);  // a.source's ground truth is the reference
  const std::string description =
      probe_recording(a.source, output.bound_intensity, options.max_frames, output);

  fs::create_directories(a.out);
  profiles::ResultsFile results(fs::path(a.out) / "samples.csv", descriptions, measures);
  if (!results.records().empty()) {
    std::cerr << "resuming: " << results.records().size() << " samples already in "
              << results.path().string() << "\n";
  }
  std::optional<runtime::LoadedStream> stream;
  if (a.in_process) stream = runtime::load_stream(a.source, options.max_frames);
  const runtime::DseSummary summary =
      runtime::run_dse(space, a.source, options, results, stream ? &*stream : nullptr);
  std::cerr << "dse: " << summary.ran << " samples run (" << summary.failed << " failed), "
            << summary.resumed << " resumed, " << summary.wall_s << " s\n";
  if (summary.left > 0) {
    std::cerr << "dse: the time budget ran out: " << summary.left
              << " samples left; the front is of the samples done (run again with the same -o to "
                 "resume)\n";
  }
  profiles::Provenance provenance = dse_provenance(given, space, description);
  provenance.method += "; errors against " + reference;
  write_outputs(results.records(), output, provenance, a.out, descriptions);
}

namespace {

struct ReportArgs {
  std::string results;
  std::string out;
  std::string dataset = "unknown";
  std::string made_by;
  OutputArgs output;
};

/// dse-report: the front, plots and report of an existing results file.
void run_dse_report(const ReportArgs& r) {
  const auto pipeline = slam::make_pipeline(r.output.pipeline);
  const auto descriptions = pipeline->describe_params();
  const auto records = profiles::read_results(r.results, descriptions);
  fs::create_directories(r.out);
  profiles::Provenance provenance;
  provenance.dataset = r.dataset;
  provenance.method = "slamadapt dse-report of " + r.results + " (" +
                      std::to_string(records.size()) + " samples" +
                      (r.made_by.empty() ? std::string() : ", made by: " + r.made_by) + ")";
  provenance.date = utc_now();
  provenance.command = "slamadapt dse-report --results " + r.results + " --out " + r.out +
                       " --objectives " + r.output.objectives + " --bound-statistic " +
                       r.output.bound_statistic + " --bound-intensity " +
                       r.output.bound_intensity + " --window-statistic " +
                       r.output.window_statistic + " --window-stride " +
                       r.output.window_stride + " --dataset '" + r.dataset + "'";
  write_outputs(records, r.output, provenance, r.out, descriptions);
}

struct HvArgs {
  std::vector<std::string> results;
  std::string objectives = "ate,time";
  std::string pipeline = std::string(slam::kDefaultPipeline);
  std::int64_t first = -1;
};

/// dse-hv: one table row per results file, its normalised hypervolume over the common frame.
void print_hypervolumes(const HvArgs& h) {
  const auto objectives = profiles::parse_objectives(h.objectives);
  const auto descriptions = slam::make_pipeline(h.pipeline)->describe_params();
  std::vector<std::vector<profiles::SampleRecord>> runs;
  for (const auto& path : h.results) runs.push_back(profiles::read_results(path, descriptions));
  std::vector<std::span<const profiles::SampleRecord>> spans(runs.begin(), runs.end());
  const profiles::HypervolumeFrame frame = profiles::hypervolume_frame(spans, objectives);
  std::cout << "| results | samples used | ok | front | normalised hypervolume |\n|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    std::vector<profiles::SampleRecord> used = runs[i];
    std::sort(used.begin(), used.end(), [](const auto& x, const auto& y) {
      return x.point.id < y.point.id;
    });
    if (h.first >= 0 && std::size_t(h.first) < used.size()) used.resize(std::size_t(h.first));
    std::size_t ok = 0;
    for (const auto& rec : used) ok += rec.ok ? 1 : 0;
    std::cout << "| " << h.results[i] << " | " << used.size() << " | " << ok << " | "
              << profiles::pareto_front(used, objectives).size() << " | "
              << profiles::normalised_hypervolume(used, objectives, frame) << " |\n";
  }
}

struct WorkerArgs {
  std::string source;
  std::string pipeline = std::string(slam::kDefaultPipeline);
  std::int64_t max_frames = 0;
  double cpu_power_w = 2.0;
  double max_lost_fraction = 0.5;
  std::string time_clock = "cpu";
  std::string gate;
  double window_s = 1.0;
};

/// dse-worker: runs the samples its parent sends; exits with the worker's code when not 0.
void run_worker(const WorkerArgs& w) {
  runtime::SampleRunOptions options;
  options.pipeline = w.pipeline;
  options.cpu_power_w = w.cpu_power_w;
  options.max_lost_fraction = w.max_lost_fraction;
  options.time_clock = w.time_clock == "wall" ? runtime::SampleRunOptions::Clock::kWall
                                              : runtime::SampleRunOptions::Clock::kCpu;
  options.gate = w.gate;
  options.window_s = w.window_s;
  std::optional<std::int64_t> max_frames;
  if (w.max_frames > 0) max_frames = w.max_frames;
  const int code = runtime::run_dse_worker(w.source, max_frames, options);
  if (code != 0) std::exit(code);
}

void add_dse_run_command(CLI::App& app) {
  auto a = std::make_shared<DseArgs>();
  CLI::App* cmd = app.add_subcommand(
      "dse", "Design space exploration: sample SLAM parameters x frame-drop rates, measure ATE, "
             "time, memory, energy and MS parameters; write the Pareto front as a profile file");
  add_dse_options(cmd, *a);
  add_output_options(cmd, a->output);
  cmd->callback([a] { run_dse_command(*a); });
}

void add_dse_merge_command(CLI::App& app) {
  auto merge_out = std::make_shared<std::string>();
  auto merge_in = std::make_shared<std::vector<std::string>>();
  CLI::App* merge = app.add_subcommand(
      "dse-merge", "Merge the samples.csv of several DSE shards into one results file");
  merge->add_option("-o,--out", *merge_out, "merged results file")->required();
  merge->add_option("inputs", *merge_in, "shard results files")->required();
  merge->callback([merge_out, merge_in] {
    std::vector<fs::path> inputs(merge_in->begin(), merge_in->end());
    const std::size_t rows = profiles::merge_results(inputs, *merge_out);
    std::cerr << "dse-merge: " << rows << " samples -> " << *merge_out << "\n";
  });
}

void add_dse_report_command(CLI::App& app) {
  auto r = std::make_shared<ReportArgs>();
  CLI::App* report = app.add_subcommand(
      "dse-report", "Front (profile file), plots and analysis from an existing results file");
  report->add_option("--results", r->results, "results file (samples.csv or a merge)")->required();
  report->add_option("-o,--out", r->out, "output folder")->required();
  report->add_option("--dataset", r->dataset, "dataset description for the provenance");
  report->add_option("--made-by", r->made_by,
                     "how the results file was made (e.g. the slamadapt dse command), for the "
                     "provenance");
  add_output_options(report, r->output);
  report->add_option("--gate", r->output.gate,
                     "the gate the results were measured with (the space's gate:), for the front's "
                     "run: section")
      ->default_str("budget (fixed-rate samples)");
  report->callback([r] { run_dse_report(*r); });
}

void add_dse_hv_command(CLI::App& app) {
  auto h = std::make_shared<HvArgs>();
  CLI::App* hv = app.add_subcommand(
      "dse-hv", "Compare DSE runs by hypervolume at equal budget (objectives normalised to [0, 1] "
                "over all the runs, reference point 1.1)");
  hv->add_option("--results", h->results, "results files (samples.csv), one per run")->required();
  hv->add_option("--objectives", h->objectives, "objectives of the hypervolume")
      ->default_val("ate,time");
  add_number(hv, "--first", h->first, NumberRule::integer_from(-1),
             "use only the first N sample ids of each run (-1 = all)");
  hv->add_option("--pipeline", h->pipeline, "SLAM pipeline the results are for");
  hv->callback([h] { print_hypervolumes(*h); });
}

void add_dse_worker_command(CLI::App& app) {
  auto w = std::make_shared<WorkerArgs>();
  CLI::App* worker = app.add_subcommand("dse-worker", "internal: one DSE worker process");
  worker->group("");  // hidden from --help
  worker->add_option("--source", w->source)->required();
  worker->add_option("--pipeline", w->pipeline);
  worker->add_option("--max-frames", w->max_frames);
  worker->add_option("--cpu-power-w", w->cpu_power_w);
  worker->add_option("--max-lost-fraction", w->max_lost_fraction);
  worker->add_option("--time-clock", w->time_clock);
  worker->add_option("--gate", w->gate);
  worker->add_option("--window-s", w->window_s);
  worker->callback([w] { run_worker(*w); });
}

}  // namespace

void add_dse_command(CLI::App& app) {
  add_dse_run_command(app);
  add_dse_merge_command(app);
  add_dse_report_command(app);
  add_dse_hv_command(app);
  add_dse_worker_command(app);
}

}  // namespace slamadapt::cli
