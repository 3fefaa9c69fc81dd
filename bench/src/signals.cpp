#include "signals.h"

#include <csignal>

namespace sb::app {
namespace {

// File-local by necessity: a signal handler has no other way to reach its flag.
std::atomic<bool> gStopRequested{false};
volatile std::sig_atomic_t gStopSignal = 0;
static_assert(std::atomic<bool>::is_always_lock_free, "the stop flag must be lock-free to be set in a handler");

extern "C" void onStopSignal(int signal) {
  if (gStopRequested.load(std::memory_order_relaxed)) {
    // The second request: give the operator the default action back.
    std::signal(signal, SIG_DFL);
  }
  gStopSignal = signal;
  gStopRequested.store(true, std::memory_order_relaxed);
}

}  // namespace

const std::atomic<bool>& installStopHandlers() {
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  // SA_RESTART: the libraries below (SQLite, Asio) need not see EINTR; the runner polls the flag
  // at least every stopPollInterval anyway.
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  return gStopRequested;
}

int stopSignal() { return static_cast<int>(gStopSignal); }

}  // namespace sb::app
