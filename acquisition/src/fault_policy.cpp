#include "acquisition/fault_policy.h"

#include <fmt/format.h>

namespace sb::acq {

std::string_view toString(Device device) {
  return nameOf(kDeviceNames, device, "runner");
}

std::string_view toString(Operation operation) {
  return nameOf(kOperationNames, operation, "query");
}

std::string_view toString(FaultAction action) {
  return nameOf(kFaultActionNames, action, "pause");
}

std::string_view toString(FaultKind kind) {
  return nameOf(kFaultKindNames, kind, "unexpected_error");
}

std::optional<FaultKind> faultKindFromString(std::string_view text) {
  return valueOf(kFaultKindNames, text);
}

namespace {

FaultDecision decide(FaultAction action, db::EventAction eventAction, db::Severity severity, FaultKind kind,
                     std::string reason) {
  return FaultDecision{action, eventAction, severity, kind, std::move(reason)};
}

FaultDecision pause(FaultKind kind, std::string reason) {
  return decide(FaultAction::Pause, db::EventAction::Paused, db::Severity::Error, kind, std::move(reason));
}

// The kind recorded for a transient link-level error; nullopt for an error that is not one.
std::optional<FaultKind> transientKind(Errc code) {
  switch (code) {
    case Errc::Timeout:
      return FaultKind::Timeout;
    case Errc::Protocol:
      return FaultKind::ProtocolError;
    case Errc::Disconnected:
      return FaultKind::Disconnected;
    case Errc::Io:
      return FaultKind::IoError;
    default:
      return std::nullopt;
  }
}

}  // namespace

FaultDecision classifyFault(const FaultContext& c) {
  const std::string device(toString(c.device));
  const std::string what = fmt::format("{} during {}: {}", device, toString(c.operation), c.error.describe());

  if (c.stopRequested || c.error.code == Errc::Aborted) {
    return decide(FaultAction::Abort, db::EventAction::Aborted, db::Severity::Warning,
                  FaultKind::StopRequested, "stop requested by the operator");
  }
  if (c.device == Device::Store || c.error.code == Errc::Storage) {
    return decide(FaultAction::Fail, db::EventAction::None, db::Severity::Error, FaultKind::StoreError,
                  fmt::format("the store refused to continue: {}", what));
  }

  // Conditions no retry can cure: the operator (or the hardware) must act first.
  const bool turntable = c.device == Device::Turntable;
  const bool starSimulator = c.device == Device::StarSimulator;
  if (c.facts.emergencyStop || (turntable && c.error.deviceCode == kEmergencyStopCode)) {
    return pause(FaultKind::EmergencyStop, fmt::format("emergency stop active: {}", what));
  }
  if (c.facts.lampFailure || (starSimulator && c.error.deviceCode == kLampFailureCode)) {
    return pause(FaultKind::LampFailure, fmt::format("star simulator lamp failure: {}", what));
  }
  if (c.facts.overTemperature || (starSimulator && c.error.deviceCode == kOverTemperatureCode)) {
    return pause(FaultKind::OverTemperature, fmt::format("star simulator over temperature: {}", what));
  }

  const bool attemptsLeft = c.attempt < c.maxAttempts;
  const auto repeatedFailures = [&](std::string_view kind) {
    return pause(FaultKind::RepeatedFailures, fmt::format("{} after {} attempt(s) at the position ({}): {}",
                                                          kind, c.attempt, c.maxAttempts, what));
  };

  const bool axisFault =
      turntable && (c.facts.faultedAxis.has_value() || c.error.deviceCode == kAxisInFaultCode ||
                    c.error.code == Errc::DeviceFault);
  if (axisFault) {
    if (c.axisFaultsCleared < kMaxAxisFaultClearsPerPosition && attemptsLeft) {
      const std::string axis = c.facts.faultedAxis ? devices::axisName(*c.facts.faultedAxis) : "both";
      return decide(FaultAction::ClearAxisAndRepeat, db::EventAction::Repeated, db::Severity::Warning,
                    FaultKind::AxisFault,
                    fmt::format("axis fault ({} axis cleared, position repeated): {}", axis, what));
    }
    return repeatedFailures("axis fault again");
  }

  const auto transient = transientKind(c.error.code);
  const bool sampling = c.operation == Operation::Sampling;
  if (transient || (sampling && c.error.code == Errc::NotUsable)) {
    const FaultKind kind = sampling ? FaultKind::TooFewSamples : *transient;
    if (attemptsLeft) {
      return decide(FaultAction::Retry, db::EventAction::Retried, db::Severity::Warning, kind,
                    fmt::format("{} (attempt {} of {}, position retried): {}", toString(kind), c.attempt,
                                c.maxAttempts, what));
    }
    return repeatedFailures(toString(kind));
  }

  // A refused command or a fault the policy has no rule for: stop and let the operator look.
  return pause(c.error.code == Errc::DeviceRefused ? FaultKind::Refused : FaultKind::UnexpectedError, what);
}

}  // namespace sb::acq
