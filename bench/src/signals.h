#pragma once
// SIGINT / SIGTERM as stop requests. The handler only stores into lock-free atomics (nothing else
// is async-signal-safe). The first signal asks the run to stop at the next position boundary, the
// second to stop now (the runner reads it between frames, discards the position in flight and
// stops the axes); both end the session `interrupted`. The second also gives both signals their
// default action back, so a third kills a program that does not react.

#include <atomic>

namespace sb::app {

// Installs the handlers for this process and unblocks both signals (a parent may have blocked
// them; one already pending is taken now). main() calls it before anything else, so that a
// signal at any moment of a run becomes a stop request. Later calls only return the flag.
const std::atomic<bool>& installStopHandlers();

// The second signal's flag (see above).
const std::atomic<bool>& stopNowFlag();

// For a command that never reads the flags: both signals get their default action back, and one
// that already arrived takes effect now (the process ends as it would have without handlers).
void restoreDefaultStopAction();

// Which signal stopped the run last, 0 if none.
int stopSignal();

}  // namespace sb::app
