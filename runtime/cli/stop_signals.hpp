// The signals that stop a command cleanly: Ctrl-C, `kill` (systemd, docker stop), a closed
// terminal. While a StopSignals lives, the first SIGINT, SIGTERM or SIGHUP sets flag() and puts
// that signal back to its default action, so a second one ends the program at once; the
// destructor restores the defaults. One at a time (the flag is process-wide).
//
//   StopSignals stop;
//   runtime.run_source(*source, &stop.flag());   // or record_to_tum(..., &stop.flag())
#pragma once

#include <atomic>

namespace slamadapt::cli {

class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /// true once a stop signal came.
  [[nodiscard]] const std::atomic<bool>& flag() const;
};

}  // namespace slamadapt::cli
