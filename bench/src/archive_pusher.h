#pragma once
// The continuous push of a running session to the lab's archive (bench file `[archive] url` and
// `push = "position" | "end"`, docs/archive.md). It sits between the runner and the program's
// progress sink: each event is forwarded at once, and a stored position only wakes a background
// worker, so acquisition never waits for the network.
//
// The worker has a read connection of its own to the store file (a WAL reader beside the
// session's writer) and its own server connection. The backlog is what the archive does not have
// yet: every push is db::archive's idempotent, resumable push of the whole session. When the
// server cannot be reached the worker stores an `archive_unreachable` event in the session, warns
// in the log and tries again with a growing pause; when it is back, an `archive_reconnected` event
// and the backlog go to the archive. Neither is ever a failure of the run.
//
// Threading: the ProgressSink calls come from the runner's thread, finish() from the thread that
// ran it (after the run, its analysis stored).

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "acquisition/bench_config.h"
#include "acquisition/progress.h"
#include "db/records.h"

namespace spdlog {
class logger;
}
namespace sb::db::archive {
class Pusher;
}

namespace sb::app {

class ArchivePusher final : public acq::ProgressSink {
 public:
  // `config.push` manual (or no url): only forwards. Borrows `inner`.
  ArchivePusher(acq::ProgressSink& inner, acq::ArchiveConfig config, std::filesystem::path store);
  // Stops the worker without a last push (finish() not called: the run failed before its end).
  ~ArchivePusher() override;
  ArchivePusher(const ArchivePusher&) = delete;
  ArchivePusher& operator=(const ArchivePusher&) = delete;

  void sessionStarted(const acq::SessionStarted& event) override;
  void sequenceStarted(const acq::SequenceStarted& event) override;
  void positionDone(const acq::PositionDone& event) override;
  void fault(const acq::FaultReported& event) override;
  void sessionFinished(const acq::SessionFinished& event) override;

  // The last push, once everything of the run is stored, bounded by `bound` (then the server
  // connection is broken off), and one line on stderr: the session fully archived, or what is
  // left for `starbench archive push`. Nothing when the bench pushes manually.
  void finish(std::string_view command, std::chrono::milliseconds bound = std::chrono::seconds(5));

 private:
  void work();
  void attempt(std::unique_lock<std::mutex>& lock);
  void recordEvent(db::Severity severity, const std::string& kind, const std::string& message);
  void stopWorker();

  acq::ProgressSink& inner_;
  const acq::ArchiveConfig config_;
  const std::filesystem::path store_;
  std::shared_ptr<spdlog::logger> log_;  // the session's log, as of sessionStarted

  std::mutex mutex_;
  std::condition_variable wake_;
  db::SessionId session_ = 0;
  bool pending_ = false;    // a position was stored since the last push began
  bool finishing_ = false;  // finish(): one last push, then stop
  bool stop_ = false;
  bool finalDone_ = false;
  bool refused_ = false;  // the archive refused the session (a conflict): no more pushes
  bool outage_ = false;
  std::chrono::milliseconds backoff_{0};
  std::chrono::steady_clock::time_point retryAt_{};
  bool upToDate_ = false;            // the last push succeeded
  long long positionsArchived_ = 0;  // as of the last push that succeeded
  std::string lastError_;
  std::unique_ptr<db::archive::Pusher> pusher_;  // the worker's; abort() from finish()
  std::thread worker_;
};

}  // namespace sb::app
