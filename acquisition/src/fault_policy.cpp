#include "acquisition/fault_policy.h"

#include <fmt/format.h>

namespace sb::acq {

std::string_view toString(Device device) {
  switch (device) {
    case Device::Turntable:
      return "turntable";
    case Device::StarSimulator:
      return "star_simulator";
    case Device::Sensor:
      return "sensor";
    case Device::Store:
      return "store";
    case Device::Runner:
      return "runner";
  }
  return "runner";
}

std::string_view toString(Operation operation) {
  switch (operation) {
    case Operation::Setup:
      return "setup";
    case Operation::Move:
      return "move";
    case Operation::Query:
      return "query";
    case Operation::WaitStable:
      return "wait_stable";
    case Operation::ReadFrame:
      return "read_frame";
    case Operation::Sampling:
      return "sampling";
    case Operation::Store:
      return "store";
    case Operation::Finish:
      return "finish";
  }
  return "query";
}

std::string_view toString(FaultAction action) {
  switch (action) {
    case FaultAction::Retry:
      return "retry";
    case FaultAction::ClearAxisAndRepeat:
      return "clear_axis_and_repeat";
    case FaultAction::Pause:
      return "pause";
    case FaultAction::Abort:
      return "abort";
    case FaultAction::Fail:
      return "fail";
  }
  return "pause";
}

namespace {

FaultDecision decide(FaultAction action, db::EventAction eventAction, db::Severity severity, std::string kind,
                     std::string reason) {
  return FaultDecision{action, eventAction, severity, std::move(kind), std::move(reason)};
}

FaultDecision pause(std::string kind, std::string reason) {
  return decide(FaultAction::Pause, db::EventAction::Paused, db::Severity::Error, std::move(kind),
                std::move(reason));
}

// The kind recorded for a transient link-level error.
std::string transientKind(const Error& error) {
  switch (error.code) {
    case Errc::Timeout:
      return "timeout";
    case Errc::Protocol:
      return "protocol_error";
    case Errc::Disconnected:
      return "disconnected";
    case Errc::Io:
      return "io_error";
    default:
      return "error";
  }
}

bool isTransient(Errc code) {
  return code == Errc::Timeout || code == Errc::Protocol || code == Errc::Disconnected || code == Errc::Io;
}

}  // namespace

FaultDecision classifyFault(const FaultContext& c) {
  const std::string device(toString(c.device));
  const std::string what = fmt::format("{} during {}: {}", device, toString(c.operation), c.error.describe());

  if (c.stopRequested || c.error.code == Errc::Aborted) {
    return decide(FaultAction::Abort, db::EventAction::Aborted, db::Severity::Warning, "stop_requested",
                  "stop requested by the operator");
  }
  if (c.device == Device::Store || c.error.code == Errc::Storage) {
    return decide(FaultAction::Fail, db::EventAction::None, db::Severity::Error, "store_error",
                  fmt::format("the store refused to continue: {}", what));
  }

  // Conditions no retry can cure: the operator (or the hardware) must act first.
  const bool turntable = c.device == Device::Turntable;
  const bool starSimulator = c.device == Device::StarSimulator;
  if (c.facts.emergencyStop || (turntable && c.error.deviceCode == kEmergencyStopCode)) {
    return pause("emergency_stop", fmt::format("emergency stop active: {}", what));
  }
  if (c.facts.lampFailure || (starSimulator && c.error.deviceCode == kLampFailureCode)) {
    return pause("lamp_failure", fmt::format("star simulator lamp failure: {}", what));
  }
  if (c.facts.overTemperature || (starSimulator && c.error.deviceCode == kOverTemperatureCode)) {
    return pause("over_temperature", fmt::format("star simulator over temperature: {}", what));
  }

  const bool attemptsLeft = c.attempt < c.maxAttempts;
  const auto repeatedFailures = [&](std::string_view kind) {
    return pause("repeated_failures", fmt::format("{} after {} attempt(s) at the position ({}): {}", kind,
                                                  c.attempt, c.maxAttempts, what));
  };

  const bool axisFault =
      turntable && (c.facts.faultedAxis.has_value() || c.error.deviceCode == kAxisInFaultCode ||
                    c.error.code == Errc::DeviceFault);
  if (axisFault) {
    if (c.axisFaultsCleared < kMaxAxisFaultClearsPerPosition && attemptsLeft) {
      const std::string axis = c.facts.faultedAxis ? devices::axisName(*c.facts.faultedAxis) : "both";
      return decide(FaultAction::ClearAxisAndRepeat, db::EventAction::Repeated, db::Severity::Warning,
                    "axis_fault",
                    fmt::format("axis fault ({} axis cleared, position repeated): {}", axis, what));
    }
    return repeatedFailures("axis fault again");
  }

  if (isTransient(c.error.code) || (c.operation == Operation::Sampling && c.error.code == Errc::NotUsable)) {
    const std::string kind = c.operation == Operation::Sampling ? "too_few_samples" : transientKind(c.error);
    if (attemptsLeft) {
      return decide(
          FaultAction::Retry, db::EventAction::Retried, db::Severity::Warning, kind,
          fmt::format("{} (attempt {} of {}, position retried): {}", kind, c.attempt, c.maxAttempts, what));
    }
    return repeatedFailures(kind);
  }

  // A refused command or a fault the policy has no rule for: stop and let the operator look.
  return pause(c.error.code == Errc::DeviceRefused ? "refused" : "unexpected_error", what);
}

}  // namespace sb::acq
