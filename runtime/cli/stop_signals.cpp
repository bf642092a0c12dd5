#include "stop_signals.hpp"

#include <csignal>

namespace slamadapt::cli {
namespace {

std::atomic<bool> g_stopped{false};

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void on_stop_signal(int signal_number) {
  g_stopped.store(true);
  std::signal(signal_number, SIG_DFL);  // a second one ends the program at once
}

}  // namespace

StopSignals::StopSignals() {
  g_stopped.store(false);
  for (const int s : kStopSignals) std::signal(s, on_stop_signal);
}

StopSignals::~StopSignals() {
  for (const int s : kStopSignals) std::signal(s, SIG_DFL);
}

const std::atomic<bool>& StopSignals::flag() const { return g_stopped; }

}  // namespace slamadapt::cli
