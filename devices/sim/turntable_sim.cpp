// The simulated turntable controller: turntable.md's command set over the AxisServo physics.

#include "devices/sim/turntable_sim.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "devices/turntable_protocol.h"

namespace sb::devices::sim {

namespace tp = turntable_protocol;

Status TurntableSimSettings::validate() const {
  auto bad = [](const std::string& what) {
    return fail(Errc::InvalidArgument, "turntable simulator: " + what);
  };
  if (vendor.empty() || model.empty() || serial.empty() || firmware.empty() ||
      !ascii::readIdentity(vendor + "," + model + "," + serial + "," + firmware)) {
    return bad("identity fields must be non-empty printable text without commas or quotes");
  }
  if (replyLatency.count() < 0 || replyLatency >= std::chrono::milliseconds(50)) {
    return bad("replyLatency must be within 0 .. 50 ms (the ICD's reply limit)");
  }
  if (resetLatency.count() < 0 || resetLatency >= std::chrono::seconds(2)) {
    return bad("resetLatency must be within 0 .. 2 s (the ICD's *RST limit)");
  }
  for (const auto* axis : {&outer, &inner}) {
    const char* name = axis == &outer ? "outer" : "inner";
    if (!(std::isfinite(axis->limits.minDeg) && std::isfinite(axis->limits.maxDeg) &&
          axis->limits.minDeg < axis->limits.maxDeg)) {
      return bad(std::string(name) + " limits must be finite with min < max");
    }
    if (!(axis->initialDeg >= axis->limits.minDeg && axis->initialDeg <= axis->limits.maxDeg)) {
      return bad(std::string(name) + " initialDeg must lie inside the limits");
    }
    if (!(axis->settleAmplitudeDeg >= 0.0 && axis->settleAmplitudeDeg <= 0.1) ||
        !(axis->settleFraction >= 0.0 && axis->settleFraction <= 1.0) || axis->settleTau.count() <= 0 ||
        !(axis->settleFrequencyHz >= 0.0 && axis->settleFrequencyHz <= 1000.0)) {
      return bad(std::string(name) +
                 " settling: amplitude 0 .. 0.1 deg, fraction 0 .. 1, tau > 0, frequency 0 .. 1000 Hz");
    }
  }
  for (const auto* harmonics : {&outerErrorHarmonics, &innerErrorHarmonics}) {
    if (harmonics->empty()) return bad("error harmonics must not be empty");
    for (const Harmonic& h : *harmonics) {
      if (h.order < 1 || !std::isfinite(h.amplitude) || !std::isfinite(h.phaseRad)) {
        return bad("error harmonics need order >= 1 and finite amplitude and phase");
      }
    }
  }
  if (!(outerErrorMinArcsec <= outerErrorMaxArcsec) || !(innerErrorMinArcsec <= innerErrorMaxArcsec) ||
      !std::isfinite(outerErrorMinArcsec + outerErrorMaxArcsec + innerErrorMinArcsec + innerErrorMaxArcsec)) {
    return bad("error extremes must be finite with min <= max");
  }
  return {};
}

namespace {
TurntableSimSettings checked(TurntableSimSettings settings) {
  if (auto ok = settings.validate(); !ok) throw std::invalid_argument(ok.error().message);
  return settings;
}
}  // namespace

TurntableSim::TurntableSim(TurntableSimSettings settings)
    : settings_(checked(std::move(settings))),
      axes_{AxisServo(settings_.outer), AxisServo(settings_.inner)},
      errors_{AngleErrorModel(settings_.outerErrorHarmonics, settings_.outerErrorMinArcsec,
                              settings_.outerErrorMaxArcsec, settings_.outer.limits.minDeg,
                              settings_.outer.limits.maxDeg),
              AngleErrorModel(settings_.innerErrorHarmonics, settings_.innerErrorMinArcsec,
                              settings_.innerErrorMaxArcsec, settings_.inner.limits.minDeg,
                              settings_.inner.limits.maxDeg)} {}

double TurntableSim::encoderDeg(Axis axis, Nanos t) const {
  return axes_[index(axis)].encoderDegAt(t);
}

double TurntableSim::trueAngleDeg(Axis axis, Nanos t) const {
  const double servoDeg = axes_[index(axis)].servoDegAt(t);
  return servoDeg + errors_[index(axis)].errorDeg(servoDeg);
}

const AngleErrorModel& TurntableSim::errorModel(Axis axis) const {
  return errors_[index(axis)];
}

void TurntableSim::injectFollowingError(Axis axis, Nanos at) {
  auto& pending = pendingFaults_[index(axis)];
  pending.push_back(at);
  std::sort(pending.begin(), pending.end());
  advance(lastEventAt_);
}

void TurntableSim::setEmergencyStop(bool pressed, Nanos now) {
  advance(now);
  if (pressed && !emergencyStop_) {
    for (AxisServo& axis : axes_) axis.stop(now, kMaxAccelDegPerS2);
  }
  emergencyStop_ = pressed;
}

void TurntableSim::advance(Nanos now) {
  lastEventAt_ = std::max(lastEventAt_, now);
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    auto& pending = pendingFaults_[i];
    while (!pending.empty() && pending.front() <= lastEventAt_) {
      axes_[i].fault(pending.front());
      pending.erase(pending.begin());
    }
  }
}

void TurntableSim::receive(std::span<const std::uint8_t> bytes, Nanos now) {
  advance(now);
  std::vector<ascii::Line> lines;
  splitter_.feed(bytes, lines);
  for (const ascii::Line& line : lines) handleLine(line, now);
}

void TurntableSim::produce(Nanos now, std::vector<std::uint8_t>& out) {
  advance(now);
  while (!replies_.empty() && replies_.front().due <= now) {
    const std::string& reply = replies_.front().bytes;
    out.insert(out.end(), reply.begin(), reply.end());
    replies_.pop_front();
  }
}

std::optional<Nanos> TurntableSim::nextOutputAt() const {
  if (replies_.empty()) return std::nullopt;
  return replies_.front().due;
}

void TurntableSim::linkReset(Nanos now) {
  advance(now);
  // Whatever was on the wire is gone: a half-received line and replies not yet sent.
  splitter_.reset();
  replies_.clear();
}

std::string TurntableSim::refuse(int code) {
  errorQueue_.push(code);
  return tp::formatErrorReply(code);
}

void TurntableSim::queueReply(std::string reply, Nanos now, std::chrono::microseconds latency) {
  Nanos due = now + std::chrono::duration_cast<Nanos>(latency);
  // Replies leave in command order, even when a quick one follows a slow *RST.
  if (!replies_.empty()) due = std::max(due, replies_.back().due);
  replies_.push_back(PendingReply{due, std::move(reply)});
}

void TurntableSim::handleLine(const ascii::Line& line, Nanos now) {
  if (line.overLength) {
    queueReply(refuse(ascii::kCommandError), now, settings_.replyLatency);
    return;
  }
  auto parsed = tp::parseCommandLine(line.text);
  if (!parsed) {
    const int code = parsed.error().deviceCode != 0 ? parsed.error().deviceCode : ascii::kCommandError;
    queueReply(refuse(code), now, settings_.replyLatency);
    return;
  }
  if (!parsed->has_value()) return;  // an empty line: no reply
  bool isReset = false;
  std::string reply = execute(**parsed, now, isReset);
  queueReply(std::move(reply), now, isReset ? settings_.resetLatency : settings_.replyLatency);
}

std::string TurntableSim::execute(const tp::Command& command, Nanos now, bool& isReset) {
  using K = tp::CommandKind;
  AxisServo& axis = axes_[index(command.axis)];
  switch (command.kind) {
    case K::Identify:
      return tp::formatIdentityReply(
          ascii::Identity{settings_.vendor, settings_.model, settings_.serial, settings_.firmware});
    case K::Reset:
      isReset = true;
      for (AxisServo& a : axes_) {
        a.stop(now, a.profile().accelDegPerS2);
        a.clearFault();
        a.restoreDefaults();
      }
      errorQueue_.clear();
      return tp::formatOkReply();
    case K::ErrorQuery:
      return tp::formatErrorQueueReply(errorQueue_.pop());
    case K::StopAll:
      for (AxisServo& a : axes_) a.stop(now, a.profile().accelDegPerS2);
      return tp::formatOkReply();
    case K::Enable:
      if (command.on) {
        if (emergencyStop_) return refuse(tp::kEmergencyStop);
      } else if (axis.movingAt(now)) {
        return refuse(tp::kNotAllowedWhileMoving);
      }
      axis.setEnabled(now, command.on);
      return tp::formatOkReply();
    case K::SetPosition: {
      const double target = quantizeDeg(command.value);
      if (!std::isfinite(command.value) || !axis.limits().contains(target)) {
        return refuse(ascii::kDataOutOfRange);
      }
      if (emergencyStop_) return refuse(tp::kEmergencyStop);
      if (axis.faulted()) return refuse(tp::kAxisInFault);
      if (!axis.enabled()) return refuse(tp::kAxisNotEnabled);
      axis.moveTo(now, target);
      return tp::formatOkReply();
    }
    case K::QueryPosition:
      return tp::formatPositionReply(axis.encoderDegAt(now));
    case K::QueryTarget:
      return tp::formatPositionReply(axis.targetDeg());
    case K::SetRate:
      if (axis.movingAt(now)) return refuse(tp::kNotAllowedWhileMoving);
      axis.profile().rateDegPerS = command.value;
      return tp::formatOkReply();
    case K::QueryRate:
      return tp::formatRateReply(axis.profile().rateDegPerS);
    case K::SetAccel:
      if (axis.movingAt(now)) return refuse(tp::kNotAllowedWhileMoving);
      axis.profile().accelDegPerS2 = command.value;
      return tp::formatOkReply();
    case K::QueryAccel:
      return tp::formatRateReply(axis.profile().accelDegPerS2);
    case K::SetWindow:
      axis.profile().windowDeg = command.value;
      return tp::formatOkReply();
    case K::QueryWindow:
      return tp::formatWindowReply(axis.profile().windowDeg);
    case K::SetDwell:
      axis.profile().dwell = std::chrono::milliseconds(command.dwellMs);
      return tp::formatOkReply();
    case K::QueryDwell:
      return tp::formatDwellReply(static_cast<int>(axis.profile().dwell.count()));
    case K::QueryLimits:
      return tp::formatLimitsReply(axis.limits());
    case K::QueryStatus: {
      AxisStatus status = axis.statusAt(now);
      status.emergencyStop = emergencyStop_;
      return tp::formatStatusReply(status);
    }
    case K::StopAxis:
      axis.stop(now, axis.profile().accelDegPerS2);
      return tp::formatOkReply();
    case K::ClearFault:
      axis.clearFault();
      return tp::formatOkReply();
  }
  return refuse(ascii::kCommandError);
}

}  // namespace sb::devices::sim
