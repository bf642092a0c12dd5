// CPU lists, affinity and thread names (see threads.hpp).
#include "slamadapt/base/threads.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "slamadapt/base/parse_number.hpp"

namespace slamadapt {

namespace {

int parse_cpu(const std::string& text, const std::string& whole) {
  try {
    return int(parse_integer(text, "CPU", NumberRule::integer_in(0, CPU_SETSIZE - 1)));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("CPU list '" + whole + "': " + e.what());
  }
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t end = text.find(sep, begin);
    parts.push_back(text.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) return parts;
    begin = end + 1;
  }
}

/// Adds "N" or "A-B" to `cpus`.
void add_cpu_item(const std::string& item, const std::string& whole, std::vector<int>& cpus) {
  const std::size_t dash = item.find('-');
  if (dash == std::string::npos) {
    cpus.push_back(parse_cpu(item, whole));
    return;
  }
  const int a = parse_cpu(item.substr(0, dash), whole), b = parse_cpu(item.substr(dash + 1), whole);
  if (b < a) throw std::invalid_argument("CPU list '" + whole + "': range '" + item + "' runs backwards");
  for (int c = a; c <= b; ++c) cpus.push_back(c);
}

void sort_unique(std::vector<int>& cpus) {
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
}

}  // namespace

std::vector<int> parse_cpu_list(const std::string& text) {
  if (text.empty()) throw std::invalid_argument("CPU list is empty");
  std::vector<int> cpus;
  for (const auto& item : split(text, ',')) {
    if (item.empty()) throw std::invalid_argument("CPU list '" + text + "': an empty item");
    add_cpu_item(item, text, cpus);
  }
  sort_unique(cpus);
  return cpus;
}

std::string format_cpu_list(const std::vector<int>& cpus) {
  std::string out;
  for (std::size_t i = 0; i < cpus.size();) {
    std::size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    if (!out.empty()) out.push_back(',');
    out.append(std::to_string(cpus[i]));
    if (j > i) out.append("-").append(std::to_string(cpus[j]));
    i = j + 1;
  }
  return out;
}

CpuAffinity parse_cpu_affinity(const std::string& text) {
  CpuAffinity a;
  std::vector<int>* list = nullptr;
  bool seen_gate = false, seen_slam = false;
  for (const auto& item : split(text, ',')) {
    if (item.empty()) throw std::invalid_argument("cpu affinity '" + text + "': an empty item");
    std::string cpus = item;
    if (const std::size_t eq = item.find('='); eq != std::string::npos) {
      const std::string key = item.substr(0, eq);
      bool& seen = key == "gate" ? seen_gate : seen_slam;
      if (key != "gate" && key != "slam") {
        throw std::invalid_argument("cpu affinity '" + text + "': unknown key '" + key +
                                    "' (known: gate, slam)");
      }
      if (seen) throw std::invalid_argument("cpu affinity '" + text + "': " + key + " given twice");
      seen = true;
      list = key == "gate" ? &a.gate : &a.slam;
      cpus = item.substr(eq + 1);
    }
    if (list == nullptr) {
      throw std::invalid_argument("cpu affinity '" + text + "': '" + item +
                                  "' before any key (write gate=CPUS,slam=CPUS)");
    }
    if (cpus.empty()) throw std::invalid_argument("cpu affinity '" + text + "': '" + item + "' has no CPU");
    add_cpu_item(cpus, text, *list);
  }
  sort_unique(a.gate);
  sort_unique(a.slam);
  return a;
}

std::string to_string(const CpuAffinity& affinity) {
  std::string out;
  if (!affinity.gate.empty()) out.append("gate=").append(format_cpu_list(affinity.gate));
  if (!affinity.slam.empty()) {
    if (!out.empty()) out.push_back(',');
    out.append("slam=").append(format_cpu_list(affinity.slam));
  }
  return out;
}

std::vector<int> this_thread_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  return cpus;
}

namespace {
// Read when the library is loaded, on the thread that loads it (the main thread, before main).
const std::vector<int> g_process_cpus = this_thread_cpus();
}  // namespace

const std::vector<int>& process_cpus() { return g_process_cpus; }

std::string affinity_problem(const CpuAffinity& affinity) {
  const std::vector<int>& allowed = process_cpus();
  for (const auto* side : {&affinity.gate, &affinity.slam}) {
    for (const int c : *side) {
      if (!std::binary_search(allowed.begin(), allowed.end(), c)) {
        return std::string(side == &affinity.gate ? "gate" : "slam") + " CPU " + std::to_string(c) +
               " is not one this process may run on (" + format_cpu_list(allowed) + ")";
      }
    }
  }
  return {};
}

std::string pin_this_thread(const std::vector<int>& cpus) {
  if (cpus.empty()) return {};
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int c : cpus) CPU_SET(c, &set);
  const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  return rc == 0 ? std::string() : "pthread_setaffinity_np(" + format_cpu_list(cpus) + "): " + std::strerror(rc);
}

void name_this_thread(const std::string& name) {
  (void)pthread_setname_np(pthread_self(), name.substr(0, 15).c_str());
}

}  // namespace slamadapt
