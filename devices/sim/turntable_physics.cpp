// Motion physics of the simulated turntable: closed-form trajectories, the servo's settling and
// in-position logic, and the frames' repeatable angle-dependent error.

#include <algorithm>
#include <cmath>
#include <numbers>

#include "devices/sim/turntable_sim.h"
#include "devices/turntable_icd.h"

namespace sb::devices::sim {
namespace {

constexpr double kNsPerS = 1e9;
// Moves shorter than this are "already there": no phases, no wobble.
constexpr double kTinyDeg = 1e-12;
constexpr std::size_t kHistoryDepth = 512;

double secondsBetween(Nanos from, Nanos to) {
  return static_cast<double>((to - from).count()) / kNsPerS;
}

}  // namespace

double quantizeDeg(double deg) {
  // Dividing the step count by 1e5 (exact integer, correctly rounded division) gives the double
  // nearest the decimal value, so -90 stays -90 and 12.34567 prints as it reads.
  return std::round(deg * turntable_icd::kStepsPerDeg) / turntable_icd::kStepsPerDeg + 0.0;
}

// ---------------------------------------------------------------------------------------------
// AxisTrajectory

AxisTrajectory AxisTrajectory::hold(Nanos start, double deg) {
  AxisTrajectory trajectory;
  trajectory.start_ = start;
  trajectory.startDeg_ = deg;
  trajectory.endPDeg_ = deg;
  trajectory.finish(deg);
  return trajectory;
}

AxisTrajectory AxisTrajectory::toTarget(Nanos start, double p0Deg, double v0DegPerS, double targetDeg,
                                        double rateDegPerS, double accelDegPerS2) {
  AxisTrajectory trajectory;
  trajectory.start_ = start;
  trajectory.startDeg_ = p0Deg;
  trajectory.endPDeg_ = p0Deg;
  trajectory.endVDegPerS_ = v0DegPerS;
  if (v0DegPerS != 0.0) {
    const double direction = v0DegPerS > 0.0 ? 1.0 : -1.0;
    const double brakingDeg = v0DegPerS * v0DegPerS / (2.0 * accelDegPerS2);
    const double aheadDeg = direction * (targetDeg - p0Deg);
    if (aheadDeg < brakingDeg - kTinyDeg) {
      // The target lies behind, or nearer than the braking distance: brake first (the only
      // overshoot physics forces), then come back from rest.
      trajectory.addPhase(std::abs(v0DegPerS) / accelDegPerS2, -direction * accelDegPerS2);
      trajectory.endVDegPerS_ = 0.0;
    }
  }
  trajectory.appendFromMoving(targetDeg, rateDegPerS, accelDegPerS2);
  trajectory.finish(targetDeg);
  return trajectory;
}

AxisTrajectory AxisTrajectory::brake(Nanos start, double p0Deg, double v0DegPerS, double rateDegPerS,
                                     double accelDegPerS2) {
  AxisTrajectory trajectory;
  trajectory.start_ = start;
  trajectory.startDeg_ = p0Deg;
  trajectory.endPDeg_ = p0Deg;
  trajectory.endVDegPerS_ = v0DegPerS;
  if (v0DegPerS != 0.0) {
    const double direction = v0DegPerS > 0.0 ? 1.0 : -1.0;
    trajectory.addPhase(std::abs(v0DegPerS) / accelDegPerS2, -direction * accelDegPerS2);
    trajectory.endVDegPerS_ = 0.0;
  }
  const double restDeg = quantizeDeg(trajectory.endPDeg_);
  trajectory.appendFromMoving(restDeg, rateDegPerS, accelDegPerS2);
  trajectory.finish(restDeg);
  return trajectory;
}

void AxisTrajectory::addPhase(double durationS, double aDegPerS2) {
  if (!(durationS > 0.0) || phaseCount_ >= static_cast<int>(phases_.size())) return;
  phases_[static_cast<std::size_t>(phaseCount_++)] =
      Phase{endTS_, durationS, endPDeg_, endVDegPerS_, aDegPerS2};
  endPDeg_ += endVDegPerS_ * durationS + 0.5 * aDegPerS2 * durationS * durationS;
  endVDegPerS_ += aDegPerS2 * durationS;
  endTS_ += durationS;
}

void AxisTrajectory::appendFromMoving(double targetDeg, double rateDegPerS, double accelDegPerS2) {
  // Precondition: the current velocity is zero or points at the target with the target at least
  // the braking distance ahead.
  const double distanceDeg = std::abs(targetDeg - endPDeg_);
  if (distanceDeg <= kTinyDeg && std::abs(endVDegPerS_) <= kTinyDeg) return;
  const double direction = targetDeg >= endPDeg_ ? 1.0 : -1.0;
  const double u = std::min(std::abs(endVDegPerS_), rateDegPerS);
  const double a = accelDegPerS2;
  const double peak = std::sqrt(a * distanceDeg + 0.5 * u * u);
  if (peak > rateDegPerS) {
    const double accelDeg = (rateDegPerS * rateDegPerS - u * u) / (2.0 * a);
    const double brakeDeg = rateDegPerS * rateDegPerS / (2.0 * a);
    addPhase((rateDegPerS - u) / a, direction * a);
    endVDegPerS_ = direction * rateDegPerS;
    addPhase((distanceDeg - accelDeg - brakeDeg) / rateDegPerS, 0.0);
    addPhase(rateDegPerS / a, -direction * a);
  } else {
    addPhase((peak - u) / a, direction * a);
    endVDegPerS_ = direction * peak;
    addPhase(peak / a, -direction * a);
  }
  endVDegPerS_ = 0.0;
}

void AxisTrajectory::finish(double finalDeg) {
  finalDeg_ = finalDeg;
  end_ = start_ + Nanos{static_cast<Nanos::rep>(std::ceil(endTS_ * kNsPerS))};
}

double AxisTrajectory::positionAt(Nanos t) const {
  if (t <= start_) return startDeg_;
  if (t >= end_) return finalDeg_;
  const double s = secondsBetween(start_, t);
  for (int i = phaseCount_ - 1; i >= 0; --i) {
    const Phase& phase = phases_[static_cast<std::size_t>(i)];
    if (s >= phase.t0S) {
      const double dt = std::min(s - phase.t0S, phase.durationS);
      if (i == phaseCount_ - 1 && s - phase.t0S >= phase.durationS) return finalDeg_;
      return phase.p0Deg + phase.v0DegPerS * dt + 0.5 * phase.aDegPerS2 * dt * dt;
    }
  }
  return startDeg_;
}

double AxisTrajectory::velocityAt(Nanos t) const {
  if (t < start_ || t >= end_) return 0.0;
  const double s = secondsBetween(start_, t);
  for (int i = phaseCount_ - 1; i >= 0; --i) {
    const Phase& phase = phases_[static_cast<std::size_t>(i)];
    if (s >= phase.t0S) {
      if (s - phase.t0S >= phase.durationS) return 0.0;
      return phase.v0DegPerS + phase.aDegPerS2 * (s - phase.t0S);
    }
  }
  return 0.0;
}

// ---------------------------------------------------------------------------------------------
// AngleErrorModel

AngleErrorModel::AngleErrorModel(std::vector<Harmonic> harmonics, double minArcsec, double maxArcsec,
                                 double rangeMinDeg, double rangeMaxDeg)
    : harmonics_(std::move(harmonics)), minArcsec_(minArcsec), maxArcsec_(maxArcsec) {
  for (const Harmonic& h : harmonics_) {
    const auto order = static_cast<std::size_t>(std::max(1, h.order));
    if (sinWeight_.size() < order) {
      sinWeight_.resize(order, 0.0);
      cosWeight_.resize(order, 0.0);
    }
    sinWeight_[order - 1] += h.amplitude * std::cos(h.phaseRad);
    cosWeight_[order - 1] += h.amplitude * std::sin(h.phaseRad);
  }
  // Dense sampling finds the basin of each extreme, golden-section search pins it down, so the
  // scaled error reaches the ICD's extremes to ~1e-12 of their span.
  constexpr double kStepDeg = 0.01;
  const int steps = std::max(2, static_cast<int>(std::ceil((rangeMaxDeg - rangeMinDeg) / kStepDeg)));
  const double step = (rangeMaxDeg - rangeMinDeg) / steps;
  int iMin = 0;
  int iMax = 0;
  double vMin = raw(rangeMinDeg);
  double vMax = vMin;
  for (int i = 1; i <= steps; ++i) {
    const double v = raw(rangeMinDeg + i * step);
    if (v < vMin) vMin = v, iMin = i;
    if (v > vMax) vMax = v, iMax = i;
  }
  auto refine = [&](int i, double sign) {
    double lo = std::max(rangeMinDeg, rangeMinDeg + (i - 1) * step);
    double hi = std::min(rangeMaxDeg, rangeMinDeg + (i + 1) * step);
    const double g = (std::sqrt(5.0) - 1.0) / 2.0;
    for (int k = 0; k < 80; ++k) {
      const double a = hi - g * (hi - lo);
      const double b = lo + g * (hi - lo);
      if (sign * raw(a) < sign * raw(b)) {
        hi = b;
      } else {
        lo = a;
      }
    }
    return raw(0.5 * (lo + hi));
  };
  rawMin_ = std::min(vMin, refine(iMin, 1.0));
  rawMax_ = std::max(vMax, refine(iMax, -1.0));
}

double AngleErrorModel::raw(double angleDeg) const {
  const double rad = angleDeg * std::numbers::pi / 180.0;
  const double s1 = std::sin(rad), c1 = std::cos(rad);
  double sinK = s1, cosK = c1, sum = 0.0;
  for (std::size_t k = 0; k < sinWeight_.size(); ++k) {
    sum += sinWeight_[k] * sinK + cosWeight_[k] * cosK;
    const double nextSin = sinK * c1 + cosK * s1;
    cosK = cosK * c1 - sinK * s1;
    sinK = nextSin;
  }
  return sum;
}

double AngleErrorModel::errorDeg(double angleDeg) const {
  if (harmonics_.empty() || !(rawMax_ > rawMin_)) return minArcsec_ / 3600.0;
  const double unit = std::clamp((raw(angleDeg) - rawMin_) / (rawMax_ - rawMin_), 0.0, 1.0);
  return (minArcsec_ + (maxArcsec_ - minArcsec_) * unit) / 3600.0;
}

// ---------------------------------------------------------------------------------------------
// AxisServo

AxisServo::AxisServo(AxisServoSettings settings)
    : settings_(settings), vibrationRandom_(settings.vibrationSeed), targetDeg_(settings.initialDeg) {
  history_.push_back(Segment{Nanos{0}, AxisTrajectory::hold(Nanos{0}, settings_.initialDeg), 0.0});
}

const AxisServo::Segment& AxisServo::segmentAt(Nanos t) const {
  for (auto it = history_.rbegin(); it != history_.rend(); ++it) {
    if (it->acceptedAt <= t) return *it;
  }
  return history_.front();
}

void AxisServo::push(Segment segment) {
  history_.push_back(std::move(segment));
  while (history_.size() > kHistoryDepth) history_.pop_front();
}

double AxisServo::wobbleDeg(const Segment& segment, Nanos t) const {
  if (segment.wobbleAmplitudeDeg == 0.0 || t < segment.trajectory.end()) return 0.0;
  const double s = secondsBetween(segment.trajectory.end(), t);
  const double tauS = std::chrono::duration<double>(settings_.settleTau).count();
  // Past 40 time constants the wobble is below 1e-17 of its start: call it gone, exactly.
  if (tauS <= 0.0 || s > 40.0 * tauS) return 0.0;
  return segment.wobbleAmplitudeDeg * std::exp(-s / tauS) *
         std::sin(2.0 * std::numbers::pi * settings_.settleFrequencyHz * s);
}

Nanos AxisServo::windowEntry(const Segment& segment, double windowDeg) const {
  const Nanos end = std::max(segment.trajectory.end(), segment.acceptedAt);
  const double amplitude = segment.wobbleAmplitudeDeg;
  // The encoder reading is quantised: it stays inside the window once the wobble's envelope is
  // below the window less half a step (or below half a step, where the reading is the target).
  const double threshold =
      std::max(windowDeg - 0.5 * turntable_icd::kResolutionDeg, 0.49 * turntable_icd::kResolutionDeg);
  if (amplitude <= threshold) return end;
  const double tauS = std::chrono::duration<double>(settings_.settleTau).count();
  return end + Nanos{static_cast<Nanos::rep>(std::ceil(tauS * std::log(amplitude / threshold) * kNsPerS))};
}

void AxisServo::excite(Segment& segment) {
  if (settings_.vibrationArcsecPerDegS2 <= 0.0 || segment.trajectory.end() <= segment.trajectory.start())
    return;
  segment.vibrationAmplitudeDeg = settings_.vibrationArcsecPerDegS2 * profile_.accelDegPerS2 / 3600.0;
  segment.vibrationPhaseRad = vibrationRandom_.uniform(0.0, 2.0 * std::numbers::pi);
}

double AxisServo::vibrationDegAt(Nanos t) const {
  const Segment& segment = segmentAt(t);
  if (segment.vibrationAmplitudeDeg == 0.0 || t < segment.trajectory.end()) return 0.0;
  const double s = secondsBetween(segment.trajectory.end(), t);
  const double tauS = std::chrono::duration<double>(settings_.vibrationTau).count();
  if (tauS <= 0.0 || s > 40.0 * tauS) return 0.0;
  return segment.vibrationAmplitudeDeg * std::exp(-s / tauS) *
         std::sin(2.0 * std::numbers::pi * settings_.vibrationFrequencyHz * s + segment.vibrationPhaseRad);
}

double AxisServo::servoDegAt(Nanos t) const {
  const Segment& segment = segmentAt(t);
  return segment.trajectory.positionAt(t) + wobbleDeg(segment, t);
}

double AxisServo::encoderDegAt(Nanos t) const {
  return quantizeDeg(servoDegAt(t));
}

bool AxisServo::movingAt(Nanos t) const {
  return segmentAt(t).trajectory.movingAt(t);
}

AxisStatus AxisServo::statusAt(Nanos t) const {
  const Segment& segment = segmentAt(t);
  AxisStatus status;
  status.enabled = enabled_;
  status.moving = segment.trajectory.movingAt(t);
  status.fault = fault_;
  if (enabled_ && !fault_ && !status.moving) {
    status.inPosition = t >= windowEntry(segment, profile_.windowDeg) + profile_.dwell;
  }
  if (!status.moving) {
    const double encoder = encoderDegAt(t);
    // A small tolerance so that a window equal to the distance to a limit counts as "within".
    const double window = profile_.windowDeg + 1e-12;
    status.atLimit = std::abs(encoder - settings_.limits.minDeg) <= window ||
                     std::abs(encoder - settings_.limits.maxDeg) <= window;
  }
  return status;
}

void AxisServo::moveTo(Nanos now, double targetDeg) {
  const Segment& current = segmentAt(now);
  const double p = servoDegAt(now);
  const double v = current.trajectory.velocityAt(now);
  const double amplitude =
      std::min(settings_.settleAmplitudeDeg, settings_.settleFraction * std::abs(targetDeg - p));
  Segment next{now,
               AxisTrajectory::toTarget(now, p, v, targetDeg, profile_.rateDegPerS, profile_.accelDegPerS2),
               amplitude};
  excite(next);
  push(std::move(next));
  targetDeg_ = targetDeg;
}

void AxisServo::stop(Nanos now, double accelDegPerS2) {
  if (!movingAt(now)) return;
  const Segment& current = segmentAt(now);
  const double p = servoDegAt(now);
  const double v = current.trajectory.velocityAt(now);
  const double rate = std::max(profile_.rateDegPerS, std::abs(v));
  AxisTrajectory trajectory = AxisTrajectory::brake(now, p, v, rate, accelDegPerS2);
  const double amplitude =
      std::min(settings_.settleAmplitudeDeg, settings_.settleFraction * std::abs(trajectory.finalDeg() - p));
  targetDeg_ = trajectory.finalDeg();
  Segment next{now, std::move(trajectory), amplitude};
  excite(next);
  push(std::move(next));
}

void AxisServo::setEnabled(Nanos now, bool on) {
  if (on == enabled_) return;
  const double p = servoDegAt(now);
  if (!on) {
    // Servo off: the frame stays where it stands (no brake model: the ICD refuses ENAB OFF while
    // the axis moves, so it is at rest or within its settling wobble).
    push(Segment{now, AxisTrajectory::hold(now, p), 0.0});
  } else {
    // Servo on: it takes the position where the frame stands (on the resolution grid) as target.
    const double target = quantizeDeg(p);
    push(Segment{now,
                 AxisTrajectory::toTarget(now, p, 0.0, target, profile_.rateDegPerS, profile_.accelDegPerS2),
                 0.0});
    targetDeg_ = target;
  }
  enabled_ = on;
}

void AxisServo::fault(Nanos now) {
  stop(now, profile_.accelDegPerS2);
  fault_ = true;
}

}  // namespace sb::devices::sim
