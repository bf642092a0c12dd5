// Everything `slamadapt run` writes and prints about a run, as one object any program attaches to
// its Runtime before start():
//
//   runtime::RunReportOptions ro;
//   ro.out_dir = "run1";
//   ro.source = uri;
//   runtime::RunReport report(rt, ro);
//   const runtime::RunSummary summary = rt.run_source(*source);   // or push() frames, then stop()
//   report.finish(summary, source.get());   // summary.json, plot.png, map; prints the summary
//
// With an output folder: trajectory.txt, groundtruth.txt, frames.csv and events.jsonl are written
// while the run goes (outputs.hpp); finish() then writes summary.json (atomically) and plot.png,
// and --map's PLY. Without one, only the printed summary. The progress line goes to stderr when it
// is a terminal, at most 4 times a second, from the runtime's notifier thread.
// finish() throws std::runtime_error naming every file that failed (after printing the summary).
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/report/outputs.hpp"
#include "slamadapt/runtime/sources/source.hpp"

namespace slamadapt::runtime {

struct RunReportOptions {
  std::string out_dir;   ///< "" = no files, only the printed summary
  // What the report says about the run beyond what the Runtime knows.
  std::string source;                  ///< the source string as given (summary.json "source")
  std::string pipeline = "kinfu";
  std::string profiles_from;           ///< profiles::LoadedProfiles::from
  bool default_profile = false;        ///< no profile file: the pipeline's defaults
  std::vector<std::string> from_file;  ///< ResolvedRun::from_file: what the profile file decided
  // What it writes.
  bool plot = true;      ///< plot.png (with out_dir)
  std::string map_ply;   ///< the fused map at the end as PLY ("" = none)
  bool progress = true;  ///< the progress line (only when stderr is a terminal)
  FILE* print_to = stdout;  ///< the printed summary (nullptr: none)
};

/// What finish() found.
struct RunOutcome {
  AccuracyResult accuracy;
  std::string tracking_line;  ///< "tracking: never lost (150 processed frames)"
  /// "targets: met" / "targets: MISSED: ..." ("" without targets); summary.json "targets" too.
  std::string targets_line;
  std::vector<std::string> write_errors;
};

class RunReport {
 public:
  /// Adds its observers to `runtime` (which must not be started) and opens the output files.
  /// Throws std::runtime_error naming a file that cannot be created.
  RunReport(Runtime& runtime, RunReportOptions options);
  ~RunReport();
  RunReport(const RunReport&) = delete;
  RunReport& operator=(const RunReport&) = delete;

  /// After the runtime stopped: closes the files, evaluates accuracy against the ground truth,
  /// writes summary.json, plot.png and the map, prints the summary. `source` (may be null) adds its
  /// counters; `interrupted`: the run was stopped by a signal. Throws as said above.
  RunOutcome finish(const RunSummary& summary, const FrameSource* source = nullptr,
                    bool interrupted = false);

  /// The recorder of the output folder (nullptr without one).
  [[nodiscard]] const RunRecorder* recorder() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slamadapt::runtime
