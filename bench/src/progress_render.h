#pragma once
// How `starbench run` shows a campaign's progress: a redrawn bar on a terminal, plain lines when
// stdout is a file or a pipe, JSON lines (acquisition's JsonLinesProgress) with --json, nothing
// with --quiet. Every renderer also writes each event to the session's log.

#include <spdlog/logger.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "acquisition/progress.h"

namespace sb::app {

enum class ProgressStyle { Auto, Bar, Lines, Json, Quiet };

// The program's log (spdlog's default logger, which the drivers write to): warnings and errors on
// stderr, the drivers' chatter ("turntable: connected on ...") too only when `verbose` (-v), and a
// wire trace the bench file asks for always; never stdout. What is said before a session log
// opens is kept (bounded) and written into it when it opens (LoggingProgress). Call once, first.
void setUpProgramLog(bool verbose);

// Forwards every event to `inner` (may be null, borrowed) and logs it to the session's log file
// `<dbPath>.session-N.log`, opened (appended to, on resume) when the session id is known. The file
// logger also becomes spdlog's default, so what the drivers log lands in the same file, and there
// only (on stderr too with -v, see setUpProgramLog).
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

// How the text renderers show the runner's times. On a simulated clock the rate, ETA and elapsed
// time are simulated time (a 12-minute campaign may take 0.3 s): they are labelled so, with the
// wall time beside them.
struct ProgressClock {
  bool simulated = false;
  double wallSeconds = 0.0;  // since the run started, on the wall clock
};

struct TextProgressOptions {
  bool bar = false;             // redrawn in place, fitted to the terminal's width
  int fd = -1;                  // the terminal the bar is fitted to (terminalColumns); -1: COLUMNS or 80
  int lineEvery = 10;           // off a terminal: a line every N positions ...
  double lineIntervalS = 10.0;  // ... or once this much wall time has passed since the last line
  bool simulatedClock = false;
};

// A bar redrawn in place ("\r"), or one line per sequence and every `lineEvery` positions (or
// `lineIntervalS` seconds).
class TextProgress final : public acq::ProgressSink {
 public:
  TextProgress(std::FILE* out, TextProgressOptions options) : out_(out), options_(options) {}
  void sessionStarted(const acq::SessionStarted& event) override;
  void sequenceStarted(const acq::SequenceStarted& event) override;
  void positionDone(const acq::PositionDone& event) override;
  void fault(const acq::FaultReported& event) override;
  void sessionFinished(const acq::SessionFinished& event) override;

 private:
  void endBar();
  ProgressClock clockNow() const;
  std::FILE* out_;
  TextProgressOptions options_;
  bool barDrawn_ = false;
  std::chrono::steady_clock::time_point startedAt_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point lastLineAt_ = startedAt_;
};

// The terminal's width in columns: TIOCGWINSZ on `fd`, else $COLUMNS, else 80.
int terminalColumns(int fd);

// "[#####.....]  42/150 pos  840/3000 samples  12.0 pos/min  ETA 9 min 00 s ...", at most
// `width` - 1 characters (never the last column, which wraps on some terminals): fields are
// shortened, then dropped, least useful first; the position count always stays. `width` <= 0: no
// bar and no limit (a plain line). `where`: the position's angles, shown when there is room.
std::string formatProgressLine(const acq::ProgressSnapshot& progress, int width, const ProgressClock& clock,
                               const std::string& where = {});
// "12 min 02 s" or, on a simulated clock, "12 min 02 s simulated (wall 0.3 s)".
std::string formatElapsed(const acq::ProgressSnapshot& progress, const ProgressClock& clock);

// The renderer for a style (Auto: Bar on a tty, else Lines); null for Quiet. The JSON sink
// writes to std::cout. `simulatedClock`: the bench runs on simulated time.
std::unique_ptr<acq::ProgressSink> makeProgressRenderer(ProgressStyle style, bool simulatedClock);

}  // namespace sb::app
