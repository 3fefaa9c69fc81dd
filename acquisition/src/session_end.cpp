#include "session_end.h"

#include <fmt/format.h>

#include <utility>

#include "acquisition/fault_policy.h"
#include "device_records.h"
#include "fault_handling.h"

namespace sb::acq {

using devices::Nanos;

SessionEnding SessionEnd::finish(db::SessionId session, SessionEnding wanted,
                                 std::unique_ptr<db::SessionWriter> writer,
                                 std::vector<db::EventRecord> looseEvents) {
  auto& clock = instruments_.clock;
  if (wanted.status != db::SessionStatus::Completed) {
    if (auto s = instruments_.turntable.stop(); !s) {
      looseEvents.push_back(
          eventAt(clock.now(), db::Severity::Warning, toString(FaultKind::StopFailed), "turntable",
                  fmt::format("could not stop the axes at the end: {}", s.error().describe()),
                  db::EventAction::None));
    }
  }
  if (finalLamp_ == FinalLamp::Off) {
    if (auto s = instruments_.starSimulator.setLamp(false); !s) {
      looseEvents.push_back(
          eventAt(clock.now(), db::Severity::Warning, toString(FaultKind::LampOffFailed), "star_simulator",
                  fmt::format("could not switch the lamp off at the end: {}", s.error().describe()),
                  db::EventAction::None));
    }
  }
  SessionEnding ended = std::move(wanted);
  if (writer) {
    auto& link = instruments_.sensor;
    db::SessionBatch loose;
    loose.events = std::move(looseEvents);
    const Nanos at = clock.now();
    loose.linkCounters.push_back(toRecord(link.counters(), at));
    loose.clockEstimates.push_back(toRecord(link.clockEstimate(), at));
    Status w = writer->writeSessionRecords(std::move(loose));
    Status closed = writer->close();
    if (!w || !closed) {
      const Error& e = !w ? w.error() : closed.error();
      if (ended.status == db::SessionStatus::Completed || ended.status == db::SessionStatus::Paused) {
        ended.status = db::SessionStatus::Failed;
        ended.reason = fmt::format("the store refused the last records: {}", e.describe());
      }
    }
    writer.reset();
  }
  if (auto s = store_.setSessionStatus(session, ended.status, ended.reason);
      !s && ended.status != db::SessionStatus::Failed) {
    ended.status = db::SessionStatus::Failed;
    ended.reason = s.error().describe();
  }
  return ended;
}

}  // namespace sb::acq
