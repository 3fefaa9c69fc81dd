#pragma once
// Typed progress events of a campaign run, and what a program does with them. The runner calls a
// ProgressSink on its own thread, synchronously, between exchanges with the instruments: a sink
// must return quickly (render, write a line) and never call back into the runner.
// JSON-lines schema: docs/runner.md.

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "acquisition/plan.h"
#include "db/records.h"

namespace sb::acq {

using Seconds = std::chrono::duration<double>;

// Counts, rates and the estimate of what is left, as of one event. Times are on the runner's
// clock (simulated time on a simulated bench).
struct ProgressSnapshot {
  int positionsDone = 0;  // complete positions, those found complete on resume included
  int positionsTotal = 0;
  long long samplesDone = 0;
  long long samplesTotal = 0;
  long long framesRejected = 0;        // invalid frames skipped this run (no star, two stars, flagged ...)
  long long framesDiscardedEarly = 0;  // exposure began before the settle instant
  int faults = 0;                      // fault events this run
  Seconds elapsed{0};                  // since this run started
  double positionsPerMinute = 0.0;     // observed this run
  Seconds eta{0};                      // remaining, from the plan's estimate scaled by the observed pace
  double fraction() const {
    return positionsTotal > 0 ? static_cast<double>(positionsDone) / positionsTotal : 0.0;
  }
};

struct SessionStarted {
  db::SessionId session = 0;
  std::string campaign;
  bool resumed = false;
  int positionsAlreadyDone = 0;  // complete before this run (resume)
  Seconds estimated{0};          // the plan's whole estimated duration (plan.h, estimateDuration)
  ProgressSnapshot progress;
};

struct SequenceStarted {
  int sequence = 0;  // PlannedSequence::index
  std::string name;
  int positions = 0;
  int positionsAlreadyDone = 0;
  ProgressSnapshot progress;
};

struct PositionDone {
  int sequence = 0;
  int position = 0;  // PlannedPosition::ordinal
  PositionRole role = PositionRole::Measurement;
  double outerDeg = 0.0;
  double innerDeg = 0.0;
  int samples = 0;
  int rejected = 0;        // invalid frames skipped at this position (all attempts)
  int discardedEarly = 0;  // frames whose exposure began before the settle instant (all attempts)
  int attempts = 1;
  Seconds settle{0};  // commanded to settled, of the attempt that was stored
  ProgressSnapshot progress;
  std::optional<db::SettleDecisionRecord> settleDecision;  // adaptive settling only
  std::string settleLeadChange;  // adaptive settling: why the samples start elsewhere from here on
};

struct FaultReported {
  int sequence = -1;  // -1: not at a position (set-up, finish)
  int position = -1;
  std::string kind;    // as in the events table
  std::string device;  // as in the events table
  std::string message;
  db::EventAction action = db::EventAction::None;
  ProgressSnapshot progress;
};

struct SessionFinished {
  db::SessionId session = 0;
  db::SessionStatus status = db::SessionStatus::Completed;
  std::string reason;
  ProgressSnapshot progress;
};

class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  virtual void sessionStarted(const SessionStarted& event) = 0;
  virtual void sequenceStarted(const SequenceStarted& event) = 0;
  virtual void positionDone(const PositionDone& event) = 0;
  virtual void fault(const FaultReported& event) = 0;
  virtual void sessionFinished(const SessionFinished& event) = 0;
};

class NullProgress final : public ProgressSink {
 public:
  void sessionStarted(const SessionStarted&) override {}
  void sequenceStarted(const SequenceStarted&) override {}
  void positionDone(const PositionDone&) override {}
  void fault(const FaultReported&) override {}
  void sessionFinished(const SessionFinished&) override {}
};

// One JSON object per event and line, flushed at once, for a program or script that follows a
// run (`starbench run --progress json`). Borrows the stream.
class JsonLinesProgress final : public ProgressSink {
 public:
  explicit JsonLinesProgress(std::ostream& out) : out_(out) {}
  void sessionStarted(const SessionStarted& event) override;
  void sequenceStarted(const SequenceStarted& event) override;
  void positionDone(const PositionDone& event) override;
  void fault(const FaultReported& event) override;
  void sessionFinished(const SessionFinished& event) override;

 private:
  std::ostream& out_;
};

// The JSON object of one event (what JsonLinesProgress writes, without the newline).
std::string toJsonLine(const SessionStarted& event);
std::string toJsonLine(const SequenceStarted& event);
std::string toJsonLine(const PositionDone& event);
std::string toJsonLine(const FaultReported& event);
std::string toJsonLine(const SessionFinished& event);

std::string_view toString(PositionRole role);  // "measurement", "reference"

// Keeps the counts of a run and derives rates and the ETA. The ETA is the plan's estimated time
// per position times the positions left, scaled by the observed pace (observed time per position
// over estimated) once a few positions of this run have been measured; until then the plan's
// estimate alone. Pure arithmetic: the caller passes the clock's readings.
class ProgressTracker {
 public:
  ProgressTracker(int positionsTotal, long long samplesTotal, Seconds estimatedTotal);

  void start(Seconds now, int positionsAlreadyDone, long long samplesAlreadyDone);
  void positionDone(int samples, int rejected, int discardedEarly);
  void fault() { ++faults_; }
  ProgressSnapshot snapshot(Seconds now) const;

 private:
  int positionsTotal_;
  long long samplesTotal_;
  Seconds estimatedPerPosition_{0};
  Seconds startedAt_{0};
  int alreadyDone_ = 0;
  int doneThisRun_ = 0;
  long long samplesDone_ = 0;
  long long rejected_ = 0;
  long long discardedEarly_ = 0;
  int faults_ = 0;
};

}  // namespace sb::acq
