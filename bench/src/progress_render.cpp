#include "progress_render.h"

#include <fmt/core.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <iostream>
#include <mutex>

#include "db/safe_file.h"

namespace sb::app {
namespace {

// The session log, appended through a file opened without following links (db/safe_file.h):
// spdlog's own file sink opens the path by name and would append to a planted link's target.
class SessionLogSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  explicit SessionLogSink(db::WriteFile file) : file_(std::move(file)) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t formatted;
    formatter_->format(msg, formatted);
    if (auto ok = file_.write(std::string_view(formatted.data(), formatted.size())); !ok && !failed_) {
      failed_ = true;  // said once; the measurement goes on
      fmt::print(stderr, "starbench: writing the session log: {}\n", ok.error().message);
    }
  }
  void flush_() override {}  // write(2) already handed every line to the kernel

 private:
  db::WriteFile file_;
  bool failed_ = false;
};

}  // namespace

std::string formatProgressLine(const acq::ProgressSnapshot& p, int barWidth) {
  std::string bar;
  if (barWidth > 0) {
    const int filled = std::clamp(static_cast<int>(p.fraction() * barWidth + 0.5), 0, barWidth);
    // Appended, not `"[" + std::string(...)`: GCC 12 at -O3 warns a false -Wrestrict on that.
    bar += '[';
    bar.append(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(barWidth - filled), '.');
    bar += "]  ";
  }
  return fmt::format("{}{}/{} pos  {}/{} samples  {:.1f} pos/min  rejected {}  faults {}  ETA {}", bar,
                     p.positionsDone, p.positionsTotal, p.samplesDone, p.samplesTotal, p.positionsPerMinute,
                     p.framesRejected, p.faults, acq::formatDuration(p.eta));
}

std::string LoggingProgress::logPath(const std::string& dbPath, long long session) {
  return fmt::format("{}.session-{}.log", dbPath, session);
}

LoggingProgress::~LoggingProgress() {
  if (log_) {
    log_->flush();
  }
}

void LoggingProgress::sessionStarted(const acq::SessionStarted& e) {
  if (!log_) {
    // A log that cannot be written (or is a link) must not stop a measurement: say so once and go on.
    auto file = db::WriteFile::open(logPath(dbPath_, e.session), db::WriteMode::Append);
    if (file) {
      log_ = std::make_shared<spdlog::logger>("session", std::make_shared<SessionLogSink>(std::move(*file)));
      log_->set_level(level_);
      log_->flush_on(spdlog::level::info);
      spdlog::set_default_logger(log_);
    } else {
      fmt::print(stderr, "starbench: session log not written: {}\n", file.error().message);
    }
  }
  if (log_) {
    log_->info("session {} {} campaign '{}', {} positions already done, estimated {}", e.session,
               e.resumed ? "resumed" : "started", e.campaign, e.positionsAlreadyDone,
               acq::formatDuration(e.estimated));
  }
  if (inner_) inner_->sessionStarted(e);
}

void LoggingProgress::logSequenceSummary() {
  const SequenceTally t = tally_;
  tally_ = SequenceTally{};
  if (!log_ || t.sequence < 0) return;
  std::string settle = t.positions > 0 ? fmt::format("settle mean {:.3f} s, max {:.3f} s",
                                                     t.settleSumS / t.positions, t.settleMaxS)
                                       : std::string("no position measured");
  if (t.adaptive > 0) {
    settle += fmt::format("; adaptive: {} frames looked at, waited {:.3f} s on average, {} capped",
                          t.framesLookedAt, t.waitedSumS / t.adaptive, t.capped);
  }
  log_->info(
      "sequence {} '{}' summary: {} positions measured this run, {} samples, {} rejected, {} early, "
      "{} retried; {}",
      t.sequence, t.name, t.positions, t.samples, t.rejected, t.early, t.retried, settle);
}

void LoggingProgress::sequenceStarted(const acq::SequenceStarted& e) {
  logSequenceSummary();
  tally_.sequence = e.sequence;
  tally_.name = e.name;
  if (log_)
    log_->info("sequence {} '{}': {} positions ({} done)", e.sequence, e.name, e.positions,
               e.positionsAlreadyDone);
  if (inner_) inner_->sequenceStarted(e);
}

void LoggingProgress::positionDone(const acq::PositionDone& e) {
  SequenceTally& t = tally_;
  ++t.positions;
  t.samples += e.samples;
  t.rejected += e.rejected;
  t.early += e.discardedEarly;
  t.retried += e.attempts > 1 ? 1 : 0;
  t.settleSumS += e.settle.count();
  t.settleMaxS = std::max(t.settleMaxS, e.settle.count());
  if (const auto& d = e.settleDecision) {
    ++t.adaptive;
    t.framesLookedAt += d->framesLookedAt;
    t.waitedSumS += static_cast<double>(d->waitedNs) * 1e-9;
    if (d->outcome == db::SettleOutcome::Capped) {
      ++t.capped;
      if (log_)
        log_->info(
            "sequence {} position {}: not settled at the cap after {} frames (score {:.2f}); measured anyway",
            e.sequence, e.position, d->framesLookedAt, d->statistic.value_or(0.0));
    }
  }
  if (log_) {
    log_->debug(
        "sequence {} position {} ({}) outer {:.5f} inner {:.5f} deg: {} samples, {} rejected, {} early, "
        "{} attempt(s), settle {:.3f} s",
        e.sequence, e.position, acq::toString(e.role), e.outerDeg, e.innerDeg, e.samples, e.rejected,
        e.discardedEarly, e.attempts, e.settle.count());
  }
  if (inner_) inner_->positionDone(e);
}

void LoggingProgress::fault(const acq::FaultReported& e) {
  if (log_) {
    log_->warn("fault at sequence {} position {}: {} on {}: {} ({})", e.sequence, e.position, e.kind,
               e.device, e.message, db::toString(e.action));
  }
  if (inner_) inner_->fault(e);
}

void LoggingProgress::sessionFinished(const acq::SessionFinished& e) {
  logSequenceSummary();
  if (log_) {
    log_->info("session {} {}{}{}", e.session, db::toString(e.status), e.reason.empty() ? "" : ": ",
               e.reason);
  }
  if (inner_) inner_->sessionFinished(e);
}

void TextProgress::endBar() {
  if (bar_ && barDrawn_) {
    std::fputc('\n', out_);
    barDrawn_ = false;
  }
}

void TextProgress::sessionStarted(const acq::SessionStarted& e) {
  fmt::print(out_, "session {} {}: campaign '{}', {} positions, {} samples, estimated {}\n", e.session,
             e.resumed ? "resumed" : "started", e.campaign, e.progress.positionsTotal,
             e.progress.samplesTotal, acq::formatDuration(e.estimated));
  if (e.resumed) fmt::print(out_, "  {} positions already stored\n", e.positionsAlreadyDone);
  std::fflush(out_);
}

void TextProgress::sequenceStarted(const acq::SequenceStarted& e) {
  endBar();
  fmt::print(out_, "sequence {} '{}': {} positions\n", e.sequence, e.name, e.positions);
  std::fflush(out_);
}

void TextProgress::positionDone(const acq::PositionDone& e) {
  if (bar_) {
    fmt::print(out_, "\r  pos ({:+.5f}, {:+.5f}) deg  {}\x1b[K", e.outerDeg, e.innerDeg,
               formatProgressLine(e.progress, 30));
    barDrawn_ = true;
  } else if (lineEvery_ > 0 && (e.progress.positionsDone % lineEvery_ == 0 ||
                                e.progress.positionsDone == e.progress.positionsTotal)) {
    fmt::print(out_, "  {}\n", formatProgressLine(e.progress, 0));
  }
  std::fflush(out_);
}

void TextProgress::fault(const acq::FaultReported& e) {
  endBar();
  fmt::print(out_, "fault: {} on {}: {} -> {}\n", e.kind, e.device, e.message, db::toString(e.action));
  std::fflush(out_);
}

void TextProgress::sessionFinished(const acq::SessionFinished& e) {
  endBar();
  fmt::print(out_, "session {} {}{}{} ({} positions, {} samples, elapsed {})\n", e.session,
             db::toString(e.status), e.reason.empty() ? "" : ": ", e.reason, e.progress.positionsDone,
             e.progress.samplesDone, acq::formatDuration(e.progress.elapsed));
  std::fflush(out_);
}

std::unique_ptr<acq::ProgressSink> makeProgressRenderer(ProgressStyle style) {
  switch (style) {
    case ProgressStyle::Quiet:
      return nullptr;
    case ProgressStyle::Json:
      return std::make_unique<acq::JsonLinesProgress>(std::cout);
    case ProgressStyle::Bar:
      return std::make_unique<TextProgress>(stdout, true);
    case ProgressStyle::Lines:
      return std::make_unique<TextProgress>(stdout, false);
    case ProgressStyle::Auto:
      break;
  }
  return std::make_unique<TextProgress>(stdout, isatty(fileno(stdout)) != 0);
}

}  // namespace sb::app
