#include "archive_pusher.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <utility>

#include "db/archive.h"

namespace sb::app {
namespace {

// The first retry after an outage starts, doubled at each failure up to the last.
constexpr std::chrono::milliseconds kFirstRetry{500};
constexpr std::chrono::milliseconds kLongestRetry{30000};
// A connection attempt of the worker gives up after this long (libpq's connect_timeout).
constexpr int kConnectTimeoutS = 5;

}  // namespace

ArchivePusher::ArchivePusher(acq::ProgressSink& inner, acq::ArchiveConfig config, std::filesystem::path store)
    : inner_(inner), config_(std::move(config)), store_(std::move(store)) {}

ArchivePusher::~ArchivePusher() {
  stopWorker();
}

void ArchivePusher::stopWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    if (pusher_) pusher_->abort();
  }
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void ArchivePusher::sessionStarted(const acq::SessionStarted& event) {
  inner_.sessionStarted(event);
  if (config_.push == acq::ArchivePush::Manual || config_.url.empty() || worker_.joinable()) return;
  log_ = spdlog::default_logger();  // the session's log from here on (LoggingProgress)
  session_ = event.session;
  pending_ = config_.push == acq::ArchivePush::Position;  // a resumed session's backlog at once
  worker_ = std::thread([this] { work(); });
}

void ArchivePusher::sequenceStarted(const acq::SequenceStarted& event) {
  inner_.sequenceStarted(event);
}

void ArchivePusher::positionDone(const acq::PositionDone& event) {
  inner_.positionDone(event);
  if (config_.push != acq::ArchivePush::Position || !worker_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    pending_ = true;
  }
  wake_.notify_one();
}

void ArchivePusher::fault(const acq::FaultReported& event) {
  inner_.fault(event);
}

void ArchivePusher::sessionFinished(const acq::SessionFinished& event) {
  inner_.sessionFinished(event);
}

void ArchivePusher::work() {
  std::unique_lock lock(mutex_);
  for (;;) {
    // In an outage a stored position does not shorten the pause; the last push does.
    const auto ready = [this] { return stop_ || finishing_ || (pending_ && !outage_ && !refused_); };
    if (outage_ && !refused_) {
      if (!wake_.wait_until(lock, retryAt_, ready)) pending_ = true;
    } else {
      wake_.wait(lock, ready);
    }
    if (stop_) return;
    const bool last = finishing_;
    if (!refused_) attempt(lock);
    if (last) {
      finalDone_ = true;
      wake_.notify_all();
      return;
    }
  }
}

// One push of the session (the lock released while it runs), and what it means for the outage.
void ArchivePusher::attempt(std::unique_lock<std::mutex>& lock) {
  pending_ = false;
  const db::SessionId session = session_;
  lock.unlock();
  Result<db::archive::PushedSession> pushed = fail(Errc::Disconnected, "not pushed");
  std::unique_ptr<db::archive::Pusher> opened;
  if (!pusher_) {
    auto made = db::archive::Pusher::open(store_, config_.url, kConnectTimeoutS);
    if (made)
      opened = std::move(*made);
    else
      pushed = tl::unexpected(Error{Errc::Storage, made.error().message});
  }
  lock.lock();
  if (opened) pusher_ = std::move(opened);
  db::archive::Pusher* pusher = pusher_.get();
  lock.unlock();
  if (pusher != nullptr) pushed = pusher->push(session);
  const std::string where = db::archive::redactUrl(config_.url);

  if (pushed) {
    if (outage_) {
      // Stored, then pushed with the backlog: the archive learns of its own outage.
      recordEvent(db::Severity::Info, "archive_reconnected",
                  fmt::format("{}: reachable again; the session's backlog is pushed", where));
      if (log_) log_->info("archive {} reachable again; pushing the backlog", where);
      if (auto again = pusher->push(session)) pushed = std::move(again);
    }
  }
  lock.lock();
  upToDate_ = pushed.has_value();
  if (pushed) {
    outage_ = false;
    backoff_ = std::chrono::milliseconds{0};
    positionsArchived_ = pushed->positionsArchived;
    return;
  }
  lastError_ = pushed.error().message;
  if (pushed.error().code != Errc::Disconnected) {
    // A conflict or a server that refuses the session does not heal by itself.
    refused_ = true;
    lock.unlock();
    recordEvent(db::Severity::Error, "archive_refused", lastError_);
    if (log_) log_->error("archive: {}; the session is no longer pushed during this run", lastError_);
    lock.lock();
    return;
  }
  backoff_ = outage_ ? std::min(backoff_ * 2, kLongestRetry) : kFirstRetry;
  retryAt_ = std::chrono::steady_clock::now() + backoff_;
  if (outage_) return;
  outage_ = true;
  lock.unlock();
  recordEvent(db::Severity::Warning, "archive_unreachable", lastError_);
  if (log_) log_->warn("archive: {}; the session goes on, and is pushed when the server is back", lastError_);
  lock.lock();
}

void ArchivePusher::recordEvent(db::Severity severity, const std::string& kind, const std::string& message) {
  if (!pusher_) return;
  db::EventRecord event;
  event.severity = severity;
  event.kind = kind;
  event.device = "archive";
  event.message = message;
  if (auto stored = pusher_->recordEvent(session_, event); !stored && log_)
    log_->warn("archive: storing the {} event: {}", kind, stored.error().message);
}

void ArchivePusher::finish(std::string_view command, std::chrono::milliseconds bound) {
  if (!worker_.joinable()) return;
  std::unique_lock lock(mutex_);
  finishing_ = true;
  wake_.notify_all();
  const bool inTime = wake_.wait_for(lock, bound, [this] { return finalDone_; });
  if (!inTime && pusher_) pusher_->abort();
  lock.unlock();
  worker_.join();

  const std::string where = db::archive::redactUrl(config_.url);
  if (inTime && upToDate_) {
    fmt::print(stderr, "starbench {}: archive: session {} is fully archived in {} ({} positions)\n", command,
               session_, where, positionsArchived_);
    return;
  }
  long long stored = -1;
  if (pusher_) {
    if (auto n = pusher_->storedPositions(session_)) stored = *n;
  }
  const std::string why =
      inTime ? lastError_ : fmt::format("{}: the last push did not end within {} ms", where, bound.count());
  fmt::print(stderr,
             "starbench {}: archive: session {} is not fully archived: {}; the archive has {} of its {} "
             "positions; `starbench archive push {} --db {} --to URL` pushes the rest\n",
             command, session_, why, positionsArchived_,
             stored >= 0 ? std::to_string(stored) : std::string("?"), session_, store_.string());
}

}  // namespace sb::app
