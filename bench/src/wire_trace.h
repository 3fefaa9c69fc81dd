#pragma once
// Where the bench's wire traces go (devices/tracing_transport.h): spdlog's default logger at the
// moment a line is written, at info level, as "wire <line>". During a run that is the session log
// (<db>.session-N.log), which only opens once the session exists, after the drivers have connected;
// so when the default logger changes, the logger taking over first receives the trace lines
// written since the previous one took over (bounded; "wire (...)" says what was left out), and the
// session log holds the whole trace from the first open, the connect's *IDN? included. Before that,
// the lines go to stderr (setUpProgramLog, progress_render.h), never to stdout.

#include <spdlog/logger.h>

#include <cstddef>
#include <deque>
#include <memory>
#include <mutex>
#include <string>

namespace sb::app {

class WireTrace {
 public:
  // Any thread: the sensor's transport may be read on another thread than the turntable's.
  void write(const std::string& line);

  // Lines kept for a logger that takes over; beyond it, the oldest go first.
  static constexpr std::size_t kMaxBacklogBytes = 1024 * 1024;

 private:
  std::mutex mutex_;
  std::shared_ptr<spdlog::logger> logger_;  // the last line's (kept alive: compared by identity)
  std::deque<std::string> backlog_;         // written to logger_, not yet to a logger after it
  std::size_t backlogBytes_ = 0;
  std::size_t backlogDropped_ = 0;
};

}  // namespace sb::app
