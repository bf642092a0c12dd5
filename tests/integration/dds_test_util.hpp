// Helpers for the DDS integration tests: loopback-only options on an explicit domain, and a second
// process (this same test executable, re-executed with SLAMADAPT_DDS_CHILD=<role>) whose stdout
// the test reads line by line.
//
// A test file registers its child roles with SLAMADAPT_DDS_CHILD_ROLES: a static initializer runs
// the role named in the environment and exits before GoogleTest starts, so a child never runs tests.
// A child that publishes to a best-effort reader of the test waits for the go file (wait_for_go_file).
// Domain ids: this engineer's tests use 40..79 only (other DDS tests may run at the same time).
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "slamadapt/runtime/dds/dds.hpp"
#include "slamadapt/runtime/dds/dds_source.hpp"

extern char** environ;

namespace slamadapt::test {

inline std::string dds_loopback_file() {
  return std::string(SLAMADAPT_SOURCE_DIR) + "/tests/support/dds_loopback.xml";
}

/// Loopback-only options on `domain_id` (40..79), topics under rt/<ns>/slamadapt/.
inline runtime::DdsOptions loopback_options(int domain_id, std::string ns = {}) {
  runtime::DdsOptions o;
  o.domain_id = domain_id;
  o.ns = std::move(ns);
  o.config_file = dds_loopback_file();
  return o;
}

inline std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::string(v) : fallback;
}

inline int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::atoi(v) : fallback;
}

/// A child process running this executable in a role; its stdout is read by lines.
class ChildProcess {
 public:
  ChildProcess(const std::string& role, const std::map<std::string, std::string>& env) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    std::vector<std::string> env_strings;
    for (char** e = environ; *e != nullptr; ++e) env_strings.emplace_back(*e);
    env_strings.push_back("SLAMADAPT_DDS_CHILD=" + role);
    for (const auto& [k, v] : env) env_strings.push_back(k + "=" + v);
    std::vector<char*> envp;
    for (auto& s : env_strings) envp.push_back(s.data());
    envp.push_back(nullptr);
    std::string exe = std::filesystem::read_symlink("/proc/self/exe").string();
    char* argv[] = {exe.data(), nullptr};
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    const int rc = posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv, envp.data());
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    if (rc != 0) {
      close(fds[0]);
      throw std::runtime_error("posix_spawn failed");
    }
    fd_ = fds[0];
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (fd_ >= 0) close(fd_);
  }

  /// The next line of the child's stdout, or "" at EOF / after `timeout`.
  std::string next_line(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      if (fd_ < 0) return {};
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return {};
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, int(left.count())) <= 0) return {};
      char chunk[4096];
      const ssize_t n = read(fd_, chunk, sizeof chunk);
      if (n <= 0) {
        close(fd_);
        fd_ = -1;
        continue;
      }
      buffer_.append(chunk, size_t(n));
    }
  }

  /// Waits for exit; the exit code, or -1 on timeout (the child is then killed) or a signal.
  int wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0) {
      int status = 0;
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      if (std::chrono::steady_clock::now() >= deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        pid_ = -1;
        return -1;
      }
      usleep(10000);
    }
    return -1;
  }

  /// Kills the child at once (SIGKILL: no DDS goodbye, as a crash).
  void kill_now() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }

 private:
  pid_t pid_ = -1;
  int fd_ = -1;
  std::string buffer_;
};

/// The go-file handshake for a child that publishes to a best-effort reader in the test (which
/// drops what a writer sends before it has matched that writer): the test starts the child with
/// DDS_GO_FILE=PATH and creates PATH once its readers have matched the child's writers
/// (dds_source_publishers); the child waits for its writers' publication-matched status and then
/// for this file before its first sample (a match is seen on each side on its own). Without
/// DDS_GO_FILE the child goes at once. false when the file never came.
inline bool wait_for_go_file(std::chrono::milliseconds timeout = std::chrono::minutes(2)) {
  const char* go = std::getenv("DDS_GO_FILE");
  if (go == nullptr) return true;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!std::filesystem::exists(go)) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    usleep(10000);
  }
  return true;
}

/// Test side of the handshake: waits (up to `timeout`) until `source`'s colour and depth readers
/// have each matched a writer, then creates `go`. false on timeout.
inline bool go_when_matched(const runtime::FrameSource& source, const std::filesystem::path& go,
                            std::chrono::milliseconds timeout = std::chrono::minutes(2)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto p = runtime::dds_source_publishers(source);
    if (p && p->colour > 0 && p->depth > 0) break;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    usleep(10000);
  }
  std::ofstream(go).put('\n');
  return true;
}

/// Runs the child role named by SLAMADAPT_DDS_CHILD (if any) and exits with its return value.
inline int run_child_role_if_asked(const std::map<std::string, std::function<int()>>& roles) {
  const char* role = std::getenv("SLAMADAPT_DDS_CHILD");
  if (role == nullptr) return 0;
  const auto it = roles.find(role);
  int rc = 2;
  if (it != roles.end()) {
    try {
      rc = it->second();
    } catch (const std::exception& e) {
      std::printf("{\"error\": \"%s\"}\n", e.what());
      rc = 3;
    }
  }
  std::fflush(stdout);
  std::exit(rc);
}

}  // namespace slamadapt::test

/// In a test file: SLAMADAPT_DDS_CHILD_ROLES({{"reader", &reader_role}, ...});
#define SLAMADAPT_DDS_CHILD_ROLES(...)                                    \
  static const int slamadapt_dds_child_roles_ = [] {                     \
    return ::slamadapt::test::run_child_role_if_asked(__VA_ARGS__);      \
  }()
