#include "progress_render.h"

#include <fmt/core.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <string_view>
#include <utility>
#include <vector>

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

 public:
  // A line already formatted (the program log's early lines).
  bool writeRaw(std::string_view line) {
    std::lock_guard lock(mutex_);
    return file_.write(line).has_value();
  }

 private:
  db::WriteFile file_;
  bool failed_ = false;
};

// stderr for the program's log: warnings and errors; everything with -v; a wire trace always,
// since the bench file asked for it (wire_trace.h writes it at info as "wire ...").
class ProgramStderrSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  explicit ProgramStderrSink(bool verbose) : verbose_(verbose) {}
  bool verbose() const { return verbose_; }

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    const std::string_view text(msg.payload.data(), msg.payload.size());
    if (!verbose_ && msg.level < spdlog::level::warn && !text.starts_with("wire ")) return;
    spdlog::memory_buf_t formatted;
    formatter_->format(msg, formatted);
    std::fwrite(formatted.data(), 1, formatted.size(), stderr);
  }
  void flush_() override { std::fflush(stderr); }

 private:
  bool verbose_;
};

// What the drivers say before the session log exists (connecting comes before the session row,
// which needs the instruments' identities): kept for the log, bounded. Wire lines are left to
// WireTrace, which hands its own backlog to the log that takes over.
class EarlyLinesSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  std::vector<std::string> take() {
    std::lock_guard lock(mutex_);
    return std::exchange(lines_, {});
  }

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    const std::string_view text(msg.payload.data(), msg.payload.size());
    if (text.starts_with("wire ") || lines_.size() >= kMaxLines) return;
    spdlog::memory_buf_t formatted;
    formatter_->format(msg, formatted);
    lines_.emplace_back(formatted.data(), formatted.size());
  }
  void flush_() override {}

 private:
  static constexpr std::size_t kMaxLines = 1000;
  std::vector<std::string> lines_;
};

}  // namespace

void setUpProgramLog(bool verbose) {
  auto logger = std::make_shared<spdlog::logger>(
      "starbench", spdlog::sinks_init_list{std::make_shared<ProgramStderrSink>(verbose),
                                           std::make_shared<EarlyLinesSink>()});
  logger->set_level(spdlog::level::debug);
  spdlog::set_default_logger(std::move(logger));
}

namespace {

// One field of the progress line: its forms from the longest to the shortest; `keep` orders what
// goes first when the line is too long (lowest first). A field with `required` is never dropped.
struct Field {
  std::vector<std::string> forms;
  int keep = 0;
  bool required = false;
  std::size_t form = 0;  // forms.size(): dropped
};

constexpr std::string_view kSeparator = "  ";

std::size_t lineLength(const std::vector<Field>& fields) {
  std::size_t n = 0;
  for (const auto& f : fields) {
    if (f.form >= f.forms.size()) continue;
    if (n > 0) n += kSeparator.size();
    n += f.forms[f.form].size();
  }
  return n;
}

// Shortens the least useful field by one step; false when nothing can be shortened any more.
bool shortenOne(std::vector<Field>& fields) {
  Field* pick = nullptr;
  for (auto& f : fields) {
    const std::size_t last = f.required ? f.forms.size() - 1 : f.forms.size();
    if (f.form >= last) continue;
    if (pick == nullptr || f.keep < pick->keep) pick = &f;
  }
  if (pick == nullptr) return false;
  ++pick->form;
  return true;
}

std::string joinFields(const std::vector<Field>& fields) {
  std::string out;
  for (const auto& f : fields) {
    if (f.form >= f.forms.size()) continue;
    if (!out.empty()) out += kSeparator;
    out += f.forms[f.form];
  }
  return out;
}

std::string wallText(double seconds) {
  return "wall " + acq::formatDuration(acq::Seconds{seconds});
}

std::string barText(double fraction, int barWidth) {
  const int filled = std::clamp(static_cast<int>(fraction * barWidth + 0.5), 0, barWidth);
  // Appended, not `"[" + std::string(...)`: GCC 12 at -O3 warns a false -Wrestrict on that.
  std::string bar;
  bar += '[';
  bar.append(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(barWidth - filled), '.');
  bar += ']';
  return bar;
}

}  // namespace

int terminalColumns(int fd) {
  winsize size{};
  if (fd >= 0 && ioctl(fd, TIOCGWINSZ, &size) == 0 && size.ws_col > 0) return size.ws_col;
  if (const char* columns = std::getenv("COLUMNS")) {
    int value = 0;
    const std::string_view text(columns);
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec == std::errc{} && end == text.data() + text.size() && value > 0) return value;
  }
  return 80;
}

std::string formatProgressLine(const acq::ProgressSnapshot& p, int width, const ProgressClock& clock,
                               const std::string& where) {
  constexpr int kMinBar = 10;
  constexpr int kMaxBar = 30;
  const bool fitted = width > 0;
  const std::string rate = fmt::format("{:.1f} pos/min", p.positionsPerMinute);
  const std::string eta = "ETA " + acq::formatDuration(p.eta);
  std::vector<Field> fields;
  // The bar's width follows the terminal's only, so it does not jump as the numbers change.
  const int barWidth = std::clamp(width / 6 - 2, kMinBar, kMaxBar);
  if (fitted) fields.push_back({{barText(p.fraction(), barWidth)}, 45});
  fields.push_back({{fmt::format("{}/{} pos", p.positionsDone, p.positionsTotal)}, 100, true});
  if (!where.empty()) fields.push_back({{where}, 20});
  fields.push_back({{fmt::format("{}/{} samples", p.samplesDone, p.samplesTotal)}, 40});
  if (clock.simulated) {
    // Rate and ETA never without the word (the shorter form drops the rate); the wall time
    // beside them goes before the bar does.
    fields.push_back({{fmt::format("{}, {} simulated", rate, eta), fmt::format("{} simulated", eta)}, 70});
    fields.push_back({{fmt::format("(wall {})", acq::formatDuration(acq::Seconds{clock.wallSeconds}))}, 42});
  } else {
    fields.push_back({{fmt::format("{}  {}", rate, eta), eta}, 70});
  }
  fields.push_back({{fmt::format("rejected {}", p.framesRejected)}, p.framesRejected > 0 ? 50 : 10});
  fields.push_back({{fmt::format("faults {}", p.faults)}, p.faults > 0 ? 90 : 15});
  if (!fitted) return joinFields(fields);

  const std::size_t room = static_cast<std::size_t>(std::max(width - 1, 1));
  while (lineLength(fields) > room && shortenOne(fields)) {
  }
  std::string line = joinFields(fields);
  if (line.size() > room) line.resize(room);
  return line;
}

std::string formatElapsed(const acq::ProgressSnapshot& p, const ProgressClock& clock) {
  const std::string elapsed = acq::formatDuration(p.elapsed);
  if (!clock.simulated) return elapsed;
  return fmt::format("{} simulated ({})", elapsed, wallText(clock.wallSeconds));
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
      auto sink = std::make_shared<SessionLogSink>(std::move(*file));
      std::vector<spdlog::sink_ptr> sinks{sink};
      // The program log's early lines go into the file first; stderr keeps only what -v asks for.
      if (auto current = spdlog::default_logger()) {
        for (const auto& other : current->sinks()) {
          if (auto early = std::dynamic_pointer_cast<EarlyLinesSink>(other)) {
            for (const auto& line : early->take()) (void)sink->writeRaw(line);
          } else if (auto err = std::dynamic_pointer_cast<ProgramStderrSink>(other); err && err->verbose()) {
            sinks.push_back(err);
          }
        }
      }
      log_ = std::make_shared<spdlog::logger>("session", sinks.begin(), sinks.end());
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
    if (log_ && !e.settleLeadChange.empty()) log_->info("sequence {} {}", e.sequence, e.settleLeadChange);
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
  if (options_.bar && barDrawn_) {
    std::fputc('\n', out_);
    barDrawn_ = false;
  }
}

ProgressClock TextProgress::clockNow() const {
  const std::chrono::duration<double> wall = std::chrono::steady_clock::now() - startedAt_;
  return ProgressClock{options_.simulatedClock, wall.count()};
}

void TextProgress::sessionStarted(const acq::SessionStarted& e) {
  startedAt_ = std::chrono::steady_clock::now();
  lastLineAt_ = startedAt_;
  // Two short lines rather than one long one: nothing the renderer prints wraps at 80 columns
  // (a campaign's own name aside).
  fmt::print(out_, "session {} {}: campaign '{}'\n  {} positions, {} samples, estimated {}{}\n", e.session,
             e.resumed ? "resumed" : "started", e.campaign, e.progress.positionsTotal,
             e.progress.samplesTotal, acq::formatDuration(e.estimated),
             options_.simulatedClock ? " (simulated time)" : "");
  if (e.resumed) fmt::print(out_, "  {} positions already stored\n", e.positionsAlreadyDone);
  std::fflush(out_);
}

void TextProgress::sequenceStarted(const acq::SequenceStarted& e) {
  endBar();
  fmt::print(out_, "sequence {} '{}': {} positions\n", e.sequence, e.name, e.positions);
  std::fflush(out_);
}

void TextProgress::positionDone(const acq::PositionDone& e) {
  if (options_.bar) {
    const std::string where = fmt::format("at ({:+.5f}, {:+.5f}) deg", e.outerDeg, e.innerDeg);
    // Fitted afresh each time: the terminal may have been resized.
    fmt::print(out_, "\r{}\x1b[K",
               formatProgressLine(e.progress, terminalColumns(options_.fd), clockNow(), where));
    barDrawn_ = true;
    std::fflush(out_);
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  const bool last = e.progress.positionsDone == e.progress.positionsTotal;
  const bool everyN = options_.lineEvery > 0 && e.progress.positionsDone % options_.lineEvery == 0;
  const bool interval = std::chrono::duration<double>(now - lastLineAt_).count() >= options_.lineIntervalS;
  if (last || everyN || interval) {
    fmt::print(out_, "  {}\n", formatProgressLine(e.progress, 0, clockNow()));
    lastLineAt_ = now;
    std::fflush(out_);
  }
}

void TextProgress::fault(const acq::FaultReported& e) {
  endBar();
  fmt::print(out_, "fault: {} on {}: {} -> {}\n", e.kind, e.device, e.message, db::toString(e.action));
  std::fflush(out_);
}

void TextProgress::sessionFinished(const acq::SessionFinished& e) {
  endBar();
  fmt::print(out_, "session {} {}{}{}\n  {} positions, {} samples, elapsed {}\n", e.session,
             db::toString(e.status), e.reason.empty() ? "" : ": ", e.reason, e.progress.positionsDone,
             e.progress.samplesDone, formatElapsed(e.progress, clockNow()));
  std::fflush(out_);
}

std::unique_ptr<acq::ProgressSink> makeProgressRenderer(ProgressStyle style, bool simulatedClock) {
  TextProgressOptions options;
  options.simulatedClock = simulatedClock;
  options.fd = fileno(stdout);
  switch (style) {
    case ProgressStyle::Quiet:
      return nullptr;
    case ProgressStyle::Json:
      return std::make_unique<acq::JsonLinesProgress>(std::cout);
    case ProgressStyle::Bar:
      options.bar = true;
      break;
    case ProgressStyle::Lines:
      break;
    case ProgressStyle::Auto:
      options.bar = isatty(options.fd) != 0;
      break;
  }
  return std::make_unique<TextProgress>(stdout, options);
}

}  // namespace sb::app
