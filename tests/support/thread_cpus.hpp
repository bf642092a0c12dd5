// The CPUs each thread of a process may run on, read from /proc (Cpus_allowed_list), for tests of
// thread pinning. Linux only.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace slamadapt::test {

struct ThreadCpus {
  std::string tid, name, cpus;  ///< task id, comm, Cpus_allowed_list ("0-1")
};

/// Every thread of `pid` ("self" for this process); empty when it is gone.
inline std::vector<ThreadCpus> thread_cpus_of(const std::string& pid) {
  std::vector<ThreadCpus> out;
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/" + pid + "/task", ec)) {
    ThreadCpus t;
    t.tid = task.path().filename().string();
    std::ifstream(task.path() / "comm") >> t.name;
    std::ifstream status(task.path() / "status");
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("Cpus_allowed_list:", 0) == 0) t.cpus = line.substr(line.find_first_not_of(" \t", 18));
    }
    out.push_back(t);
  }
  return out;
}

}  // namespace slamadapt::test
