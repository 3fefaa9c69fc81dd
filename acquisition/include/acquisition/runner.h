#pragma once
// The campaign runner: walks a plan position by position against the three instruments and
// stores every position whole through the db SessionWriter (the frames of a position come
// through a PositionSampler, position_sampler.h). Procedure, discard rule, fault
// policy, stop and resume semantics: docs/runner.md.
//
// Threading: run() and resume() block the calling thread for the whole run and make every call
// into the instruments, the store and the progress sink from it. The stop flag may be set from
// any thread (a signal handler's flag, a UI thread); it is read at every position boundary, and
// RunnerOptions::stopNow between frames. Either ends the session `interrupted` (resumable).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include "acquisition/bench_config.h"
#include "acquisition/instruments.h"
#include "acquisition/plan.h"
#include "acquisition/position_sampler.h"
#include "acquisition/progress.h"
#include "analysis/result.h"
#include "db/records.h"
#include "db/store.h"

namespace sb::acq {

struct RunnerOptions {
  // Call connect() / open() on the instruments before anything else (off: the program has).
  bool connectInstruments = true;
  // Set both axes' motion profile from the bench file before the first move.
  bool applyProfiles = true;
  // The ICD's bound on a star list's latency after its exposure end (star-sensor-link.md): used
  // for the conservative exposure start while the link's clock estimate is not yet valid.
  std::chrono::milliseconds starListLatencyBound{5};
  // No frame for this long at a position is a sensor timeout (0: the bench's sensor.frameTimeout).
  std::chrono::milliseconds frameTimeout{0};
  // next() is called with at most this timeout, so a stop request is seen within it.
  std::chrono::milliseconds stopPollInterval{100};
  // Stop now (the program's second signal): read between frames; the position in flight is
  // discarded and the axes stopped. The constructor's stop flag waits for the position boundary.
  // Not owned; null: no stop-now.
  const std::atomic<bool>* stopNow = nullptr;
  bool storeWindows = true;  // raw windows of the accepted samples (sensor test mode)
  bool storeHealth = true;

  Status validate() const;
};

// What a run ended with. A run that could not start at all (no store, a plan the store cannot
// take) is an error value of run() / resume() instead.
struct RunOutcome {
  db::SessionId session = 0;
  db::SessionStatus status = db::SessionStatus::Completed;
  std::string reason;           // empty when completed
  int positionsStored = 0;      // stored by this run
  int positionsSkipped = 0;     // found complete in the store (resume)
  long long samplesStored = 0;  // by this run
  long long framesRejected = 0;
  long long framesDiscardedEarly = 0;
  int faults = 0;  // fault events this run recorded
};

class CampaignRunner {
 public:
  // Borrows everything; all must outlive the runner. The store is used for sessions, sequences
  // and resume; positions go through a SessionWriter the runner opens on store.path().
  CampaignRunner(const Plan& plan, const BenchConfig& bench, Instruments instruments, db::Store& store,
                 ProgressSink& progress, const std::atomic<bool>& stopRequested, RunnerOptions options = {});

  // A new session (info as the program fills it; empty *IDN? fields are filled from identify()).
  Result<RunOutcome> run(db::SessionInfo info);
  // Continues a stored session of the same plan at its first incomplete position.
  Result<RunOutcome> resume(db::SessionId session);

 private:
  struct Impl;

  const Plan& plan_;
  const BenchConfig& bench_;
  Instruments instruments_;
  db::Store& store_;
  ProgressSink& progress_;
  const std::atomic<bool>& stop_;
  RunnerOptions options_;
};

}  // namespace sb::acq
