#pragma once
// The runner's fault handling (docs/runner.md, "Fault policy" and "Events"): the status bits read
// before classifying a fault, the decision of classifyFault() and the event it leaves, clearing a
// faulted axis, and the warnings for skipped frames and for the links' own recoveries. What
// follows a decision (retry, pause, abort) stays with the runner. Threading: the runner's thread
// only.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "acquisition/fault_policy.h"
#include "acquisition/instruments.h"
#include "acquisition/plan.h"
#include "acquisition/position_sampler.h"
#include "db/records.h"
#include "runner_step.h"

namespace sb::acq {

// An events row stamped with the host time it happened at.
db::EventRecord eventAt(devices::Nanos at, db::Severity severity, std::string_view kind, std::string device,
                        std::string message, db::EventAction action);

class FaultHandling {
 public:
  // Borrowed for the run: the runner's instruments; maxAttempts is the campaign's
  // max_attempts_per_position.
  FaultHandling(const Instruments& instruments, int maxAttempts)
      : instruments_(instruments), maxAttempts_(maxAttempts) {}

  struct Decided {
    FaultDecision decision;
    db::EventRecord record;
  };
  Decided decide(const Fault& f, int attempt, int axisClears);

  // After a failed move: where each axis is going now, as the controller says (AXn:TARG?).
  db::EventRecord axisTargets();

  // Clears the axis the fault named (both when none did); the event of the first clear that
  // failed, empty when all were cleared.
  std::optional<db::EventRecord> clearFaultedAxes(const Fault& f);

  // Events for the frames an attempt skipped, one per reason (not one per frame).
  void logRejections(const std::map<Rejection, int>& rejections, const PlannedSequence& seq,
                     const PlannedPosition& pos, int attempt, std::vector<db::EventRecord>& events);

  // Events for the links' own recoveries since the last look, one per link and kind:
  // - link_reconnected: the link was lost and re-established (the driver reconnected by itself; a
  //   served instrument may have been taken over by another host);
  // - link_resync (the ASCII links): a lost, late or garbled reply the driver recovered from by
  //   itself. Invisible in the data, but a fault on the line all the same, and a rising count is
  //   how a failing cable or a flaky bridge shows before it fails outright.
  void logLinkEvents(std::vector<db::EventRecord>& events);

 private:
  FaultFacts gatherFacts(const Fault& f);
  db::EventRecord event(db::Severity severity, std::string_view kind, std::string device, std::string message,
                        db::EventAction action);
  void reportRise(std::vector<db::EventRecord>& events, FaultKind kind, const char* device, std::uint64_t now,
                  std::uint64_t& seenSoFar);

  Instruments instruments_;
  int maxAttempts_;
  struct LinkCountsSeen {
    std::uint64_t turntableReconnects = 0, starSimulatorReconnects = 0, sensorReconnects = 0;
    std::uint64_t turntableResyncs = 0, starSimulatorResyncs = 0;
  } seen_;
};

}  // namespace sb::acq
