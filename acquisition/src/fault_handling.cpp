#include "fault_handling.h"

#include <fmt/format.h>

#include <array>
#include <utility>

namespace sb::acq {

using devices::Axis;

namespace {

// The skipped-frames event's words for each reason.
constexpr auto kRejectionWords = std::to_array<EnumName<Rejection>>({
    {Rejection::NoStar, "with no star"},
    {Rejection::MultipleStars, "with more than one star"},
    {Rejection::Saturated, "with a saturated star"},
    {Rejection::FlaggedStar, "with a star touching its window edge or blended"},
    {Rejection::SensorStatus, "with a sensor status bit set"},
});
static_assert(listsEveryEnumerator(kRejectionWords));

std::string_view describeRejection(Rejection reason) {
  return nameOf(kRejectionWords, reason, toString(reason));
}

}  // namespace

db::EventRecord eventAt(devices::Nanos at, db::Severity severity, std::string_view kind, std::string device,
                        std::string message, db::EventAction action) {
  return db::EventRecord{at.count(),        severity,           std::string(kind),
                         std::move(device), std::move(message), action};
}

db::EventRecord FaultHandling::event(db::Severity severity, std::string_view kind, std::string device,
                                     std::string message, db::EventAction action) {
  return eventAt(instruments_.clock.now(), severity, kind, std::move(device), std::move(message), action);
}

void FaultHandling::logRejections(const std::map<Rejection, int>& rejections, const PlannedSequence& seq,
                                  const PlannedPosition& pos, int attempt,
                                  std::vector<db::EventRecord>& events) {
  for (const auto& [reason, count] : rejections) {
    events.push_back(event(db::Severity::Warning, toString(reason), "sensor",
                           fmt::format("{} frame(s) {} skipped at {} position {} (attempt {})", count,
                                       describeRejection(reason), seq.name, pos.ordinal, attempt),
                           db::EventAction::Ignored));
  }
}

void FaultHandling::logLinkEvents(std::vector<db::EventRecord>& events) {
  const auto& instruments = instruments_;
  reportRise(events, FaultKind::LinkReconnected, "turntable", instruments.turntable.reconnects(),
             seen_.turntableReconnects);
  reportRise(events, FaultKind::LinkReconnected, "star_simulator", instruments.starSimulator.reconnects(),
             seen_.starSimulatorReconnects);
  reportRise(events, FaultKind::LinkReconnected, "sensor", instruments.sensor.counters().reconnects,
             seen_.sensorReconnects);
  reportRise(events, FaultKind::LinkResync, "turntable", instruments.turntable.resyncs(),
             seen_.turntableResyncs);
  reportRise(events, FaultKind::LinkResync, "star_simulator", instruments.starSimulator.resyncs(),
             seen_.starSimulatorResyncs);
}

void FaultHandling::reportRise(std::vector<db::EventRecord>& events, FaultKind kind, const char* device,
                               std::uint64_t now, std::uint64_t& seenSoFar) {
  if (now <= seenSoFar) return;
  const std::uint64_t since = now - seenSoFar;
  seenSoFar = now;
  const std::string message =
      kind == FaultKind::LinkResync
          ? fmt::format(
                "link resynchronised {} time(s) ({} since connecting): a reply was lost, late "
                "or garbled and the identity checked again",
                since, now)
          : fmt::format(
                "link lost and re-established {} time(s) ({} since connecting); another host "
                "may have taken the instrument over",
                since, now);
  events.push_back(event(db::Severity::Warning, toString(kind), device, message, db::EventAction::None));
}

FaultFacts FaultHandling::gatherFacts(const Fault& f) {
  FaultFacts facts;
  const bool deviceTrouble = f.error.code == Errc::DeviceFault || f.error.code == Errc::DeviceRefused;
  if (!deviceTrouble) return facts;
  // A failed read-back here changes nothing: the error value alone then decides.
  if (f.device == Device::Turntable) {
    for (Axis axis : {Axis::Outer, Axis::Inner}) {
      if (auto st = instruments_.turntable.status(axis)) {
        facts.emergencyStop = facts.emergencyStop || st->emergencyStop;
        if (st->fault && !facts.faultedAxis) facts.faultedAxis = axis;
      }
    }
  } else if (f.device == Device::StarSimulator) {
    if (auto st = instruments_.starSimulator.status()) {
      facts.lampFailure = st->lampFailure;
      facts.overTemperature = st->overTemperature;
    }
  }
  return facts;
}

db::EventRecord FaultHandling::axisTargets() {
  std::string message = "after the failed move:";
  for (Axis axis : {Axis::Outer, Axis::Inner}) {
    auto t = instruments_.turntable.target(axis);
    message += t ? fmt::format(" {} axis going to {:.5f} deg;", devices::axisName(axis), *t)
                 : fmt::format(" {} axis target unknown ({});", devices::axisName(axis), t.error().message);
  }
  message.pop_back();
  return event(db::Severity::Info, toString(FaultKind::AxisTargets), "turntable", std::move(message),
               db::EventAction::None);
}

FaultHandling::Decided FaultHandling::decide(const Fault& f, int attempt, int axisClears) {
  FaultContext ctx;
  ctx.device = f.device;
  ctx.operation = f.operation;
  ctx.error = f.error;
  ctx.facts = gatherFacts(f);
  ctx.attempt = attempt;
  ctx.maxAttempts = maxAttempts_;
  ctx.axisFaultsCleared = axisClears;
  ctx.stopRequested = f.error.code == Errc::Aborted;
  FaultDecision d = classifyFault(ctx);
  const Device recordedDevice = d.kind == FaultKind::StopRequested ? Device::Runner : f.device;
  db::EventRecord e =
      event(d.severity, toString(d.kind), std::string(toString(recordedDevice)), d.reason, d.eventAction);
  return Decided{std::move(d), std::move(e)};
}

std::optional<db::EventRecord> FaultHandling::clearFaultedAxes(const Fault& f) {
  const FaultFacts facts = gatherFacts(f);
  std::vector<Axis> axes;
  if (facts.faultedAxis) {
    axes.push_back(*facts.faultedAxis);
  } else {
    axes = {Axis::Outer, Axis::Inner};
  }
  for (Axis axis : axes) {
    if (auto s = instruments_.turntable.clearFault(axis); !s) {
      return event(
          db::Severity::Error, toString(FaultKind::ClearFaultFailed), "turntable",
          fmt::format("could not clear the {} axis fault: {}", devices::axisName(axis), s.error().describe()),
          db::EventAction::Paused);
    }
  }
  return std::nullopt;
}

}  // namespace sb::acq
