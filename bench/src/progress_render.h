#pragma once
// How `starbench run` shows a campaign's progress: a redrawn bar on a terminal, plain lines when
// stdout is a file or a pipe, JSON lines (acquisition's JsonLinesProgress) with --json, nothing
// with --quiet. Every renderer also writes each event to the session's log.

#include <spdlog/logger.h>

#include <cstdio>
#include <memory>
#include <string>

#include "acquisition/progress.h"

namespace sb::app {

enum class ProgressStyle { Auto, Bar, Lines, Json, Quiet };

// Forwards every event to `inner` (may be null, borrowed) and logs it to the session's log file
// `<dbPath>.session-N.log`, opened (appended to, on resume) when the session id is known. The file
// logger also becomes spdlog's default, so what the drivers log lands in the same file.
class LoggingProgress final : public acq::ProgressSink {
 public:
  // `level`: info writes a line per sequence (its summary), per fault and per position measured
  // with a flag (an adaptive settle that hit its cap); debug adds a line per position.
  LoggingProgress(acq::ProgressSink* inner, std::string dbPath,
                  spdlog::level::level_enum level = spdlog::level::info)
      : inner_(inner), dbPath_(std::move(dbPath)), level_(level) {}
  ~LoggingProgress() override;
  static std::string logPath(const std::string& dbPath, long long session);
  void sessionStarted(const acq::SessionStarted& event) override;
  void sequenceStarted(const acq::SequenceStarted& event) override;
  void positionDone(const acq::PositionDone& event) override;
  void fault(const acq::FaultReported& event) override;
  void sessionFinished(const acq::SessionFinished& event) override;

 private:
  // What a sequence's summary line reports, gathered from its positionDone events.
  struct SequenceTally {
    int sequence = -1;
    std::string name;
    int positions = 0;
    long long samples = 0;
    long long rejected = 0;
    long long early = 0;
    int retried = 0;  // positions that needed more than one attempt
    double settleSumS = 0.0;
    double settleMaxS = 0.0;
    int adaptive = 0;  // positions with an adaptive settle decision ...
    int capped = 0;    // ... of which measured at the cap
    long long framesLookedAt = 0;
    double waitedSumS = 0.0;
  };
  void logSequenceSummary();

  acq::ProgressSink* inner_;
  std::string dbPath_;
  spdlog::level::level_enum level_;
  std::shared_ptr<spdlog::logger> log_;
  SequenceTally tally_;
};

// A bar redrawn in place ("\r"), or one line per sequence and every `lineEvery` positions.
class TextProgress final : public acq::ProgressSink {
 public:
  TextProgress(std::FILE* out, bool bar, int lineEvery = 10) : out_(out), bar_(bar), lineEvery_(lineEvery) {}
  void sessionStarted(const acq::SessionStarted& event) override;
  void sequenceStarted(const acq::SequenceStarted& event) override;
  void positionDone(const acq::PositionDone& event) override;
  void fault(const acq::FaultReported& event) override;
  void sessionFinished(const acq::SessionFinished& event) override;

 private:
  void endBar();
  std::FILE* out_;
  bool bar_;
  int lineEvery_;
  bool barDrawn_ = false;
};

// "[#####.....]  42/150 pos  840/3000 samples  12.0 pos/min  ETA 9 min 00 s"
std::string formatProgressLine(const acq::ProgressSnapshot& progress, int barWidth);

// The renderer for a style (Auto: Bar on a tty, else Lines); null for Quiet. The JSON sink
// writes to std::cout.
std::unique_ptr<acq::ProgressSink> makeProgressRenderer(ProgressStyle style);

}  // namespace sb::app
