// The simulated turntable controller: turntable.md's command set over the AxisServo physics.

#include "devices/sim/turntable_sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "devices/turntable_codec.h"
#include "devices/turntable_icd.h"

namespace sb::devices::sim {

namespace tp = turntable_codec;
namespace icd = turntable_icd;

Status TurntableSimSettings::validate() const {
  auto bad = [](const std::string& what) {
    return fail(Errc::InvalidArgument, "turntable simulator: " + what);
  };
  if (vendor.empty() || model.empty() || serial.empty() || firmware.empty() ||
      !ascii::readIdentity(vendor + "," + model + "," + serial + "," + firmware)) {
    return bad("identity fields must be non-empty printable text without commas or quotes");
  }
  if (replyLatency.count() < 0 || replyLatency >= icd::kReplyTimeout) {
    return bad(fmt::format("replyLatency must be within 0 .. {} ms (the ICD's reply limit)",
                           icd::kReplyTimeout.count()));
  }
  if (resetLatency.count() < 0 || resetLatency >= icd::kResetTimeout) {
    return bad(fmt::format("resetLatency must be within 0 .. {} s (the ICD's *RST limit)",
                           std::chrono::duration<double>(icd::kResetTimeout).count()));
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
    if (!(axis->vibrationArcsecPerDegS2 >= 0.0 && axis->vibrationArcsecPerDegS2 <= 10.0) ||
        axis->vibrationTau.count() <= 0 ||
        !(axis->vibrationFrequencyHz > 0.0 && axis->vibrationFrequencyHz <= 1000.0)) {
      return bad(std::string(name) +
                 " vibration: 0 .. 10 arcsec per deg/s^2, tau > 0, frequency above 0 .. 1000 Hz");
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

namespace {
// Each axis' vibration from its own stream of the turntable's seed.
AxisServoSettings seeded(AxisServoSettings axis, std::uint64_t seed, std::uint64_t stream) {
  axis.vibrationSeed = analysis::Random(seed).split(stream).nextU64();
  return axis;
}
}  // namespace

TurntableSim::TurntableSim(TurntableSimSettings settings)
    : AsciiInstrument(tp::kDialect, settings.replyLatency),
      settings_(checked(std::move(settings))),
      axes_{AxisServo(seeded(settings_.outer, settings_.seed, 0)),
            AxisServo(seeded(settings_.inner, settings_.seed, 1))},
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
  const AxisServo& servo = axes_[index(axis)];
  const double servoDeg = servo.servoDegAt(t);
  return servoDeg + errors_[index(axis)].errorDeg(servoDeg) + servo.vibrationDegAt(t);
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
    for (AxisServo& axis : axes_) axis.stop(now, icd::kMaxAccelDegPerS2);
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

void TurntableSim::produce(Nanos now, std::vector<std::uint8_t>& out) {
  advance(now);
  AsciiInstrument::produce(now, out);
}

void TurntableSim::linkReset(Nanos now) {
  advance(now);
  AsciiInstrument::linkReset(now);
}

std::optional<AsciiInstrument::Answer> TurntableSim::answer(std::string_view line, Nanos now) {
  auto parsed = tp::parseCommandLine(line);
  if (!parsed) return Answer{refuse(parsed.error()), settings_.replyLatency};
  if (!parsed->has_value()) return std::nullopt;  // an empty line: no reply
  bool isReset = false;
  std::string reply = execute(**parsed, now, isReset);
  return Answer{std::move(reply), isReset ? settings_.resetLatency : settings_.replyLatency};
}

std::string TurntableSim::execute(const tp::Command& command, Nanos now, bool& isReset) {
  using K = tp::CommandKind;
  AxisServo& axis = axes_[index(command.axis)];
  switch (command.kind) {
    case K::Identify:
      return ascii::formatIdentityReply(
          ascii::Identity{settings_.vendor, settings_.model, settings_.serial, settings_.firmware});
    case K::Reset:
      isReset = true;
      for (AxisServo& a : axes_) {
        a.stop(now, a.profile().accelDegPerS2);
        a.clearFault();
        a.restoreDefaults();
      }
      clearErrors();
      return ascii::formatOkReply();
    case K::ErrorQuery:
      return nextQueuedError();
    case K::StopAll:
      for (AxisServo& a : axes_) a.stop(now, a.profile().accelDegPerS2);
      return ascii::formatOkReply();
    case K::Enable:
      if (command.on) {
        if (emergencyStop_) return refuse(icd::kEmergencyStop);
      } else if (axis.movingAt(now)) {
        return refuse(icd::kNotAllowedWhileMoving);
      }
      axis.setEnabled(now, command.on);
      return ascii::formatOkReply();
    case K::SetPosition: {
      const double target = quantizeDeg(command.value);
      if (!std::isfinite(command.value) || !axis.limits().contains(target)) {
        return refuse(ascii::kDataOutOfRange);
      }
      if (emergencyStop_) return refuse(icd::kEmergencyStop);
      if (axis.faulted()) return refuse(icd::kAxisInFault);
      if (!axis.enabled()) return refuse(icd::kAxisNotEnabled);
      axis.moveTo(now, target);
      return ascii::formatOkReply();
    }
    case K::QueryPosition:
      return tp::formatPositionReply(axis.encoderDegAt(now));
    case K::QueryTarget:
      return tp::formatPositionReply(axis.targetDeg());
    case K::SetRate:
      if (axis.movingAt(now)) return refuse(icd::kNotAllowedWhileMoving);
      axis.profile().rateDegPerS = command.value;
      return ascii::formatOkReply();
    case K::QueryRate:
      return tp::formatRateReply(axis.profile().rateDegPerS);
    case K::SetAccel:
      if (axis.movingAt(now)) return refuse(icd::kNotAllowedWhileMoving);
      axis.profile().accelDegPerS2 = command.value;
      return ascii::formatOkReply();
    case K::QueryAccel:
      return tp::formatRateReply(axis.profile().accelDegPerS2);
    case K::SetWindow:
      axis.profile().windowDeg = command.value;
      return ascii::formatOkReply();
    case K::QueryWindow:
      return tp::formatWindowReply(axis.profile().windowDeg);
    case K::SetDwell:
      axis.profile().dwell = std::chrono::milliseconds(command.dwellMs);
      return ascii::formatOkReply();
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
      return ascii::formatOkReply();
    case K::ClearFault:
      axis.clearFault();
      return ascii::formatOkReply();
  }
  return refuse(ascii::kCommandError);
}

}  // namespace sb::devices::sim
