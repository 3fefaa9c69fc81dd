#include "signals.h"

#include <csignal>

namespace sb::app {
namespace {

// File-local by necessity: a signal handler has no other way to reach its flags.
std::atomic<bool> gStopRequested{false};
std::atomic<bool> gStopNow{false};
std::atomic<int> gSignals{0};
volatile std::sig_atomic_t gStopSignal = 0;
static_assert(std::atomic<bool>::is_always_lock_free,
              "the stop flags must be lock-free to be set in a handler");
static_assert(std::atomic<int>::is_always_lock_free,
              "the signal count must be lock-free to be set in a handler");

void setAction(void (*handler)(int)) {
  struct sigaction action {};
  action.sa_handler = handler;
  sigemptyset(&action.sa_mask);
  // SA_RESTART: the libraries below (SQLite, Asio) need not see EINTR; the runner polls the
  // flags at least every stopPollInterval anyway.
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, nullptr);  // sigaction is async-signal-safe
  sigaction(SIGTERM, &action, nullptr);
}

extern "C" void onStopSignal(int signal) {
  gStopSignal = signal;
  if (gSignals.fetch_add(1, std::memory_order_relaxed) >= 1) {
    gStopNow.store(true, std::memory_order_relaxed);
    setAction(SIG_DFL);
  }
  gStopRequested.store(true, std::memory_order_relaxed);
}

}  // namespace

const std::atomic<bool>& installStopHandlers() {
  static const bool installed = [] {
    setAction(onStopSignal);
    sigset_t both;
    sigemptyset(&both);
    sigaddset(&both, SIGINT);
    sigaddset(&both, SIGTERM);
    sigprocmask(SIG_UNBLOCK, &both, nullptr);
    return true;
  }();
  (void)installed;
  return gStopRequested;
}

const std::atomic<bool>& stopNowFlag() {
  return gStopNow;
}

void restoreDefaultStopAction() {
  setAction(SIG_DFL);
  if (const int signal = gStopSignal; signal != 0) std::raise(signal);
}

int stopSignal() {
  return static_cast<int>(gStopSignal);
}

}  // namespace sb::app
