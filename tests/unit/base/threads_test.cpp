// CPU lists and the runtime's CPU affinity spec (threads.hpp): parsing, its errors by part,
// formatting back, the check against the CPUs this process may use, and pinning a thread.
#include "slamadapt/base/threads.hpp"

#include <gtest/gtest.h>
#include <sched.h>

#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace slamadapt {
namespace {

std::string error_of(const std::string& spec) {
  try {
    (void)parse_cpu_affinity(spec);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(CpuList, ReadsNumbersAndRangesSortedAndUniqueAndFormatsThemBack) {
  EXPECT_EQ(parse_cpu_list("3,0-2,2"), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(format_cpu_list({0, 1, 2, 3, 5, 7, 8}), "0-3,5,7-8");
  EXPECT_EQ(format_cpu_list({}), "");
  for (const char* bad : {"", "1,", "a", "3-1", "-1", "1.5", "99999"}) {
    EXPECT_THROW((void)parse_cpu_list(bad), std::invalid_argument) << bad;
  }
}

TEST(CpuAffinitySpec, KeysTakeTheListsAfterThem) {
  const CpuAffinity a = parse_cpu_affinity("gate=0,slam=1-3,5");
  EXPECT_EQ(a.gate, (std::vector<int>{0}));
  EXPECT_EQ(a.slam, (std::vector<int>{1, 2, 3, 5}));
  EXPECT_EQ(to_string(a), "gate=0,slam=1-3,5");
  EXPECT_EQ(to_string(parse_cpu_affinity("slam=2")), "slam=2");
  EXPECT_TRUE(parse_cpu_affinity("slam=2").gate.empty());
}

TEST(CpuAffinitySpec, ABadSpecIsRefusedNamingThePart) {
  EXPECT_NE(error_of("cpu=1").find("unknown key 'cpu'"), std::string::npos) << error_of("cpu=1");
  EXPECT_NE(error_of("1,gate=0").find("'1' before any key"), std::string::npos);
  EXPECT_NE(error_of("gate=0,gate=1").find("gate given twice"), std::string::npos);
  EXPECT_NE(error_of("gate=").find("has no CPU"), std::string::npos);
  EXPECT_NE(error_of("gate=0,,slam=1").find("empty item"), std::string::npos);
  EXPECT_NE(error_of("slam=x").find("'x'"), std::string::npos) << error_of("slam=x");
}

TEST(CpuAffinitySpec, ACpuTheProcessMayNotUseIsAProblemNamingIt) {
  const std::vector<int> allowed = process_cpus();
  ASSERT_FALSE(allowed.empty());
  EXPECT_EQ(affinity_problem({allowed, allowed}), "");
  const std::string problem = affinity_problem({{}, {CPU_SETSIZE - 1}});
  EXPECT_NE(problem.find("slam CPU " + std::to_string(CPU_SETSIZE - 1)), std::string::npos) << problem;
}

TEST(PinThisThread, PutsTheCallingThreadOnTheGivenCpus) {
  const std::vector<int> allowed = this_thread_cpus();
  ASSERT_FALSE(allowed.empty());
  const int last = allowed.back();
  std::vector<int> seen;
  std::string error = "not run";
  std::thread t([&] {
    error = pin_this_thread({last});
    seen = this_thread_cpus();
  });
  t.join();
  EXPECT_EQ(error, "");
  EXPECT_EQ(seen, (std::vector<int>{last}));
  EXPECT_EQ(this_thread_cpus(), allowed) << "the caller's own affinity is untouched";
  EXPECT_EQ(process_cpus(), allowed) << "what the process was started on";
}

}  // namespace
}  // namespace slamadapt
