// Running many DSE samples: in this process (one at a time) or in worker processes.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include "slamadapt/runtime/lab/dse_runner.hpp"
#include "slamadapt/slam/factory.hpp"

namespace slamadapt::runtime {

namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::string> row_header(const SampleRunOptions& run) {
  const auto pipeline = slam::make_pipeline(run.pipeline);
  return profiles::results_header(pipeline->describe_params(), dse_measure_names(run.divergence));
}

std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buffer[32];
  const long total = long(std::lround(s));
  if (total >= 3600) {
    std::snprintf(buffer, sizeof buffer, "%ldh%02ldm", total / 3600, (total / 60) % 60);
  } else {
    std::snprintf(buffer, sizeof buffer, "%ldm%02lds", total / 60, total % 60);
  }
  return buffer;
}

class Progress {
 public:
  Progress(bool enabled, std::int64_t total) : enabled_(enabled), total_(total) {
    tty_ = isatty(STDERR_FILENO) != 0;
  }
  void update(std::int64_t done, std::int64_t failed, int running) {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double eta = done > 0 ? elapsed / double(done) * double(total_ - done) : NAN;
    constexpr int kWidth = 30;
    const int filled = total_ > 0 ? int(kWidth * done / total_) : kWidth;
    std::string bar(std::size_t(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(stderr, "%sdse [%s] %lld/%lld samples, %lld failed, %d running, %s elapsed, ETA %s%s",
                 tty_ ? "\r" : "", bar.c_str(), (long long)done, (long long)total_,
                 (long long)failed, running, duration_text(elapsed).c_str(),
                 done > 0 ? duration_text(eta).c_str() : "?", tty_ ? "   " : "\n");
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool enabled_;
  bool tty_ = false;
  std::int64_t total_;
  Clock::time_point start_ = Clock::now();
};

struct Worker {
  pid_t pid = -1;
  int to_worker = -1;    // its stdin
  int from_worker = -1;  // its result channel
  std::string buffer;    // partial line read so far
  std::optional<profiles::SamplePoint> busy;
  Clock::time_point started;
};

Worker spawn_worker(const std::vector<std::string>& argv) {
  int in_pipe[2], out_pipe[2];
  if (pipe2(in_pipe, O_CLOEXEC) != 0 || pipe2(out_pipe, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("dse: cannot create a pipe: ") + std::strerror(errno));
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("dse: fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec. A worker dies with its parent, however the
    // parent ends (SIGTERM, SIGKILL, a crash): nobody would read what it measures.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // the parent ended before prctl
    dup2(in_pipe[0], STDIN_FILENO);
    dup2(out_pipe[1], STDOUT_FILENO);
    execv(args[0], args.data());
    _exit(127);
  }
  close(in_pipe[0]);
  close(out_pipe[1]);
  Worker w;
  w.pid = pid;
  w.to_worker = in_pipe[1];
  w.from_worker = out_pipe[0];
  return w;
}

bool write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += std::size_t(n);
  }
  return true;
}

std::string exit_text(int status) {
  if (WIFSIGNALED(status)) {
    return std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  }
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  return "ended";
}

void stop_worker(Worker& w, bool kill_it) {
  if (w.to_worker >= 0) close(w.to_worker);
  if (w.from_worker >= 0) close(w.from_worker);
  w.to_worker = w.from_worker = -1;
  if (w.pid > 0) {
    if (kill_it) kill(w.pid, SIGKILL);
    int status = 0;
    waitpid(w.pid, &status, 0);
  }
  w.pid = -1;
}

// The counts of one run_dse call, kept as samples finish, and the progress line they drive.
struct Tally {
  DseSummary& summary;
  profiles::ResultsFile& results;
  Progress& progress;
  std::int64_t done = 0;
  std::int64_t failed = 0;
  std::optional<Clock::time_point> deadline;  ///< no sample is started after it

  /// Past the time budget: the pending samples are left (counted in summary.left).
  bool out_of_time(std::deque<std::int64_t>& pending) {
    if (!deadline || Clock::now() < *deadline || pending.empty()) return false;
    summary.left += std::int64_t(pending.size());
    pending.clear();
    return true;
  }

  void record(const profiles::SampleRecord& r, int running) {
    results.append(r);
    ++summary.ran;
    ++done;
    if (!r.ok) {
      ++summary.failed;
      ++failed;
    }
    progress.update(done, failed, running);
  }
};

// The ids of this shard still to run, in order; counts owned and resumed ones into `summary`.
std::deque<std::int64_t> pending_ids(const DseOptions& options,
                                     const profiles::ResultsFile& results, DseSummary& summary) {
  std::deque<std::int64_t> pending;
  for (std::int64_t id = 0; id < options.budget; ++id) {
    if (!options.shard.owns(id)) continue;
    ++summary.owned;
    if (results.has(id)) {
      ++summary.resumed;
    } else {
      pending.push_back(id);
    }
  }
  return pending;
}

std::int64_t count_failed(const profiles::ResultsFile& results) {
  std::int64_t failed = 0;
  for (const auto& r : results.records()) failed += r.ok ? 0 : 1;
  return failed;
}

void run_in_process(const LoadedStream& stream, const profiles::Sampler& sampler,
                    const DseOptions& options, std::deque<std::int64_t>& pending, Tally& tally) {
  while (!pending.empty() && !tally.out_of_time(pending)) {
    const std::int64_t id = pending.front();
    pending.pop_front();
    const profiles::SamplePoint point =
        sampler.propose(id, options.budget, tally.results.records());
    tally.record(run_sample(stream, point, options.run), 0);
  }
}

// The worker command line: options.worker_command followed by what the worker must share.
std::vector<std::string> worker_argv(const std::string& source_uri, const DseOptions& options) {
  std::vector<std::string> argv = options.worker_command;
  argv.insert(argv.end(), {"--source", source_uri, "--pipeline", options.run.pipeline,
                           "--cpu-power-w", std::to_string(options.run.cpu_power_w),
                           "--max-lost-fraction", std::to_string(options.run.max_lost_fraction),
                           "--time-clock",
                           options.run.time_clock == SampleRunOptions::Clock::kCpu ? "cpu"
                                                                                   : "wall"});
  if (options.max_frames) {
    argv.insert(argv.end(), {"--max-frames", std::to_string(*options.max_frames)});
  }
  if (!options.run.gate.empty()) argv.insert(argv.end(), {"--gate", options.run.gate});
  {
    char window[32];
    std::snprintf(window, sizeof window, "%.17g", options.run.window_s);
    argv.insert(argv.end(), {"--window-s", window});
  }
  return argv;
}

// The worker processes of one run_dse call.
// Protocol (one line each way per sample, both in the results-file row format of
// profiles/dse.hpp, with the header both sides derive from the pipeline and the measures):
//   parent -> worker stdin:  the sample (a row holding only its point)
//   worker -> parent:        the finished record's row, on the worker's original stdout
// A worker runs one sample at a time, so its peak memory and CPU time belong to that sample. A
// worker that dies or exceeds the timeout is killed and restarted; its sample is recorded as failed.
class WorkerPool {
 public:
  WorkerPool(const profiles::ParamSpace& space, const std::string& source_uri,
             const DseOptions& options, const profiles::Sampler& sampler,
             std::deque<std::int64_t>& pending, Tally& tally)
      : options_(options),
        sampler_(sampler),
        pending_(pending),
        tally_(tally),
        header_(row_header(options.run)),
        descriptions_(space.descriptions),
        argv_(worker_argv(source_uri, options)) {}

  void run() {
    signal(SIGPIPE, SIG_IGN);  // a dead worker must not kill the parent on write
    const int count = int(std::min<std::int64_t>(options_.workers, std::int64_t(pending_.size())));
    for (int i = 0; i < count; ++i) workers_.push_back(spawn_worker(argv_));
    while (true) {
      dispatch();
      if (running() == 0 && pending_.empty()) break;
      poll_once();
    }
    for (Worker& w : workers_) stop_worker(w, false);
  }

 private:
  int running() const {
    return int(std::count_if(workers_.begin(), workers_.end(),
                             [](const Worker& w) { return w.busy.has_value(); }));
  }

  void fail_busy(Worker& w, const std::string& why) {
    profiles::SampleRecord r;
    r.point = *w.busy;
    r.ok = false;
    r.error = why;
    r.wall_s = std::chrono::duration<double>(Clock::now() - w.started).count();
    w.busy.reset();
    tally_.record(r, running());
  }

  void dispatch() {
    if (tally_.out_of_time(pending_)) return;
    for (Worker& w : workers_) {
      if (w.busy || pending_.empty()) continue;
      if (w.pid < 0) w = spawn_worker(argv_);
      profiles::SampleRecord request;
      request.point = sampler_.propose(pending_.front(), options_.budget, tally_.results.records());
      pending_.pop_front();
      w.busy = request.point;
      w.started = Clock::now();
      if (!write_all(w.to_worker, profiles::format_results_row(request, header_) + "\n")) {
        stop_worker(w, true);
        fail_busy(w, "worker process could not be given the sample (it ended at start-up)");
      }
    }
  }

  void poll_once() {
    std::vector<pollfd> fds;
    std::vector<Worker*> owners;
    for (Worker& w : workers_) {
      if (!w.busy) continue;
      fds.push_back({w.from_worker, POLLIN, 0});
      owners.push_back(&w);
    }
    const int ready = poll(fds.data(), fds.size(), 250);
    if (ready < 0 && errno != EINTR) throw std::runtime_error("dse: poll failed");
    for (std::size_t i = 0; i < fds.size(); ++i) {
      Worker& w = *owners[i];
      if (fds[i].revents != 0) {
        read_from(w);
        continue;
      }
      if (options_.sample_timeout_s > 0.0 &&
          std::chrono::duration<double>(Clock::now() - w.started).count() >
              options_.sample_timeout_s) {
        stop_worker(w, true);
        w.buffer.clear();
        fail_busy(w, "timed out after " + std::to_string(options_.sample_timeout_s) + " s");
      }
    }
  }

  void read_from(Worker& w) {
    char chunk[65536];
    const ssize_t n = read(w.from_worker, chunk, sizeof chunk);
    if (n > 0) {
      w.buffer.append(chunk, std::size_t(n));
      take_line(w);
      return;
    }
    if (n < 0 && errno == EINTR) return;
    // EOF: the worker died in the middle of the sample.
    int status = 0;
    waitpid(w.pid, &status, 0);
    w.pid = -1;
    stop_worker(w, false);
    w.buffer.clear();
    fail_busy(w, "worker process " + exit_text(status) + " during the sample");
  }

  // Records the worker's result once a whole line has arrived.
  void take_line(Worker& w) {
    const std::size_t eol = w.buffer.find('\n');
    if (eol == std::string::npos) return;
    const std::string line = w.buffer.substr(0, eol);
    w.buffer.erase(0, eol + 1);
    profiles::SampleRecord r;
    try {
      r = profiles::parse_results_row(line, header_, descriptions_);
    } catch (const std::exception& e) {
      r.point = *w.busy;
      r.ok = false;
      r.error = std::string("worker sent a malformed result: ") + e.what();
    }
    r.point.origin = w.busy->origin;
    w.busy.reset();
    tally_.record(r, running());
  }

  const DseOptions& options_;
  const profiles::Sampler& sampler_;
  std::deque<std::int64_t>& pending_;
  Tally& tally_;
  const std::vector<std::string> header_;
  const std::vector<slam::ParamDescription> descriptions_;
  const std::vector<std::string> argv_;
  std::vector<Worker> workers_;
};

}  // namespace

void DseOptions::validate() const {
  if (budget <= 0) {
    throw profiles::DseError("--budget must be > 0 (got " + std::to_string(budget) + ")");
  }
  if (workers < 1) throw profiles::DseError("--workers must be >= 1");
  if (worker_command.empty() && workers != 1) {
    throw profiles::DseError("in-process runs use exactly one worker");
  }
  if (max_frames && *max_frames < 2) throw profiles::DseError("--max-frames must be >= 2");
  if (!(sample_timeout_s >= 0.0)) throw profiles::DseError("--sample-timeout must be >= 0");
  if (!(time_budget_s >= 0.0) || !std::isfinite(time_budget_s)) {
    throw profiles::DseError("--time-budget must be a finite duration >= 0");
  }
  sampler.validate();
  try {
    run.validate();
  } catch (const std::invalid_argument& e) {
    throw profiles::DseError(e.what());
  }
}

DseSummary run_dse(const profiles::ParamSpace& space, const std::string& source_uri,
                   const DseOptions& options, profiles::ResultsFile& results,
                   const LoadedStream* stream) {
  options.validate();
  const auto start = Clock::now();
  const profiles::Sampler sampler(space, options.sampler);
  DseSummary summary;
  std::deque<std::int64_t> pending = pending_ids(options, results, summary);
  Progress progress(options.progress, summary.owned);
  Tally tally{summary, results, progress, summary.resumed, count_failed(results), std::nullopt};
  if (options.time_budget_s > 0.0) {
    tally.deadline = start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(options.time_budget_s));
  }
  progress.update(tally.done, tally.failed, 0);

  if (options.worker_command.empty()) {
    if (stream == nullptr) throw profiles::DseError("in-process DSE needs a loaded stream");
    run_in_process(*stream, sampler, options, pending, tally);
  } else {
    WorkerPool(space, source_uri, options, sampler, pending, tally).run();
  }
  progress.finish();
  summary.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return summary;
}

int run_dse_worker(const std::string& source_uri, std::optional<std::int64_t> max_frames,
                   const SampleRunOptions& options) {
  // Results go to the original stdout; anything else printed (logs) goes to stderr.
  const int results_fd = dup(STDOUT_FILENO);
  dup2(STDERR_FILENO, STDOUT_FILENO);
  if (results_fd < 0) return 2;
  try {
    options.validate();
    const LoadedStream stream = load_stream(source_uri, max_frames);
    const auto pipeline = slam::make_pipeline(options.pipeline);
    const auto descriptions = pipeline->describe_params();
    const std::vector<std::string> header =
        profiles::results_header(descriptions, dse_measure_names(options.divergence));
    std::string line;
    while (std::getline(std::cin, line)) {
      profiles::SampleRecord request = profiles::parse_results_row(line, header, descriptions);
      const profiles::SampleRecord r = run_sample(stream, request.point, options);
      if (!write_all(results_fd, profiles::format_results_row(r, header) + "\n")) return 3;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slamadapt dse-worker: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace slamadapt::runtime
