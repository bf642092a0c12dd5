// Where threads run: CPU lists ("0-3,5", as `taskset -c` writes them), the CPU affinity of the
// runtime's two sides (RuntimeOptions::cpu_affinity, `slamadapt run --cpu-affinity`), pinning and
// naming the calling thread. Linux (pthread_setaffinity_np, pthread_setname_np); CPU ids are the
// kernel's, 0 .. CPU_SETSIZE-1.
#pragma once

#include <string>
#include <vector>

namespace slamadapt {

/// The CPUs of each side of a run; an empty list leaves that side where the process runs.
///   gate: the gate stage and the notifier (and, in `slamadapt run`, the source and DDS threads)
///   slam: the SLAM thread, its watchdog and the pipeline's worker threads
struct CpuAffinity {
  std::vector<int> gate, slam;
  [[nodiscard]] bool empty() const { return gate.empty() && slam.empty(); }
};

/// "0-3,5" -> {0, 1, 2, 3, 5} (sorted, unique). Throws std::invalid_argument naming the bad part.
[[nodiscard]] std::vector<int> parse_cpu_list(const std::string& text);
/// {0, 1, 2, 3, 5} -> "0-3,5"; {} -> "".
[[nodiscard]] std::string format_cpu_list(const std::vector<int>& cpus);

/// "gate=0,slam=1-3,5": a key starts a list, and the numbers and ranges after it belong to it until
/// the next key. Keys gate and slam, each at most once. Throws std::invalid_argument naming the part.
[[nodiscard]] CpuAffinity parse_cpu_affinity(const std::string& text);
/// The form parse_cpu_affinity reads; "" when empty.
[[nodiscard]] std::string to_string(const CpuAffinity& affinity);

/// The CPUs the process was started on (its affinity when this library was loaded, e.g. as
/// `taskset` set it): what `affinity_problem` checks against, whatever threads were pinned since.
[[nodiscard]] const std::vector<int>& process_cpus();
/// The calling thread's CPUs now.
[[nodiscard]] std::vector<int> this_thread_cpus();
/// "" when every CPU of `affinity` is one of process_cpus(), else why not (one line).
[[nodiscard]] std::string affinity_problem(const CpuAffinity& affinity);

/// Pins the calling thread to `cpus` (nothing when empty). "" on success, else the error.
std::string pin_this_thread(const std::vector<int>& cpus);
/// Names the calling thread (`top -H`, /proc/PID/task/TID/comm); cut to 15 characters.
void name_this_thread(const std::string& name);

}  // namespace slamadapt
