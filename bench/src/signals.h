#pragma once
// SIGINT / SIGTERM as a stop request. The handler only stores into a lock-free atomic (nothing
// else is async-signal-safe); the runner reads the flag at every position boundary and between
// frames, and marks the session aborted.

#include <atomic>

namespace sb::app {

// Installs the handlers for this process (once; later calls only return the flag) and returns
// the flag they set. A second signal while stopping restores the default action, so an operator
// can still kill a run that does not react.
const std::atomic<bool>& installStopHandlers();

// Which signal stopped the run, 0 if none.
int stopSignal();

}  // namespace sb::app
