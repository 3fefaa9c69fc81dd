#pragma once
// The simulated two-axis turntable: the controller side of ../shared/protocols/turntable.md, byte
// for byte, over plain motion physics.
//
// Three layers, each testable alone:
//   AxisTrajectory   one time-optimal, rate- and acceleration-limited move in closed form
//                    (trapezoid or triangle, from any starting velocity, so a retarget never
//                    teleports and never overshoots more than braking at the limit requires);
//   AxisServo        one axis: the history of its moves, the settling wobble after each one, the
//                    in-window / dwell logic, enable, fault and stop;
//   AngleErrorModel  the frame's repeatable angle-dependent error (true angle - encoder angle).
// TurntableSim puts two axes behind the ICD's command set (the line link, error queue and reply
// queue are AsciiInstrument's). docs/simulated-instruments.md lists every choice made where the
// ICD is silent.
//
// Time: every call carries `now`; calls come with non-decreasing `now` from one thread (see
// instrument.h). Angle queries at an earlier instant (the sensor's exposure mid-times) are
// answered from a bounded history of moves.

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/random.h"
#include "devices/clock.h"
#include "devices/sim/ascii_instrument.h"
#include "devices/turntable.h"

namespace sb::devices::turntable_codec {
struct Command;
}

namespace sb::devices::sim {

// Rounds to the encoder/target resolution (turntable_icd::kResolutionDeg), -0 as 0.
double quantizeDeg(double deg);

// One move from (p0, v0) at `start` to rest at `target`, bang-coast-bang at the limits.
class AxisTrajectory {
 public:
  // Standing still at `deg` from `start` on.
  static AxisTrajectory hold(Nanos start, double deg);
  // Time-optimal path to `targetDeg`; if v0 points away from the target, or the target is nearer
  // than the braking distance, the axis first brakes to rest (the unavoidable overshoot) and then
  // makes a rest-to-rest move back. Requires rate > 0, accel > 0, |v0| <= rate.
  static AxisTrajectory toTarget(Nanos start, double p0Deg, double v0DegPerS, double targetDeg,
                                 double rateDegPerS, double accelDegPerS2);
  // Brakes at `accelDegPerS2` to rest; then creeps to the nearest resolution step, so the target
  // the controller reports (position at rest) is one the encoder can read exactly.
  static AxisTrajectory brake(Nanos start, double p0Deg, double v0DegPerS, double rateDegPerS,
                              double accelDegPerS2);

  double positionAt(Nanos t) const;  // t before start: the start position
  double velocityAt(Nanos t) const;
  Nanos start() const { return start_; }
  Nanos end() const { return end_; }
  double startDeg() const { return startDeg_; }
  double finalDeg() const { return finalDeg_; }
  bool movingAt(Nanos t) const { return t >= start_ && t < end_; }

 private:
  struct Phase {
    double t0S = 0.0;  // seconds after start_
    double durationS = 0.0;
    double p0Deg = 0.0;
    double v0DegPerS = 0.0;
    double aDegPerS2 = 0.0;
  };
  void addPhase(double durationS, double aDegPerS2);
  void appendRestToRest(double targetDeg, double rateDegPerS, double accelDegPerS2);
  void appendFromMoving(double targetDeg, double rateDegPerS, double accelDegPerS2);
  void finish(double finalDeg);

  Nanos start_{0};
  Nanos end_{0};
  double startDeg_ = 0.0;
  double finalDeg_ = 0.0;
  // Kinematic state at the end of the phases appended so far (used while building).
  double endPDeg_ = 0.0;
  double endVDegPerS_ = 0.0;
  double endTS_ = 0.0;
  std::array<Phase, 6> phases_{};
  int phaseCount_ = 0;
};

// The repeatable error of one frame as a function of its angle: a fixed sum of harmonics, scaled
// so that over the axis' range it spans exactly [minArcsec, maxArcsec].
struct Harmonic {
  int order = 1;
  double amplitude = 1.0;  // relative; the sum is rescaled
  double phaseRad = 0.0;
};

class AngleErrorModel {
 public:
  AngleErrorModel() = default;
  AngleErrorModel(std::vector<Harmonic> harmonics, double minArcsec, double maxArcsec, double rangeMinDeg,
                  double rangeMaxDeg);
  // true angle - encoder angle, degrees
  double errorDeg(double angleDeg) const;
  double minArcsec() const { return minArcsec_; }
  double maxArcsec() const { return maxArcsec_; }

 private:
  double raw(double angleDeg) const;
  std::vector<Harmonic> harmonics_;
  // Each harmonic as a_k cos(phi_k) sin(k theta) + a_k sin(phi_k) cos(k theta), by order: one
  // sincos of the angle and the angle-addition recurrence give every order (the true angle is
  // asked for at each of a frame's truth instants).
  std::vector<double> sinWeight_;
  std::vector<double> cosWeight_;
  double minArcsec_ = 0.0;
  double maxArcsec_ = 0.0;
  double rawMin_ = 0.0;
  double rawMax_ = 1.0;
};

struct AxisServoSettings {
  AxisLimits limits{-180.0, 180.0};
  double initialDeg = 0.0;
  // Settling after a move: servo position = target + A exp(-s/tau) sin(2 pi f s), s after the end
  // of the trajectory, A = min(settleAmplitudeDeg, settleFraction * |move distance|).
  double settleAmplitudeDeg = 0.0002;
  double settleFraction = 0.1;
  std::chrono::microseconds settleTau{30000};
  double settleFrequencyHz = 12.0;
  // The payload's ringing after a move, which the encoder does not see (the sensor's mount flexes
  // between the encoder and the optics): the true angle gains V exp(-s/tau) sin(2 pi f s + phase)
  // from the end of each move's trajectory until the next move starts, V = vibrationArcsecPerDegS2
  // x the profile's acceleration, the phase uniform from the axis' seeded source. 0: off (the
  // default; no random draw then, so a bench without it is what it was).
  double vibrationArcsecPerDegS2 = 0.0;
  std::chrono::microseconds vibrationTau{200000};
  double vibrationFrequencyHz = 3.0;
  std::uint64_t vibrationSeed = 0;
};

class AxisServo {
 public:
  explicit AxisServo(AxisServoSettings settings);

  // Physics (any t; before the last event the bounded history answers).
  double servoDegAt(Nanos t) const;      // the frame as the encoder sees it, unquantised
  double vibrationDegAt(Nanos t) const;  // the payload's ringing on top (not seen by the encoder)
  double encoderDegAt(Nanos t) const;    // quantised to the resolution, what AXn:POS? reports
  bool movingAt(Nanos t) const;
  AxisStatus statusAt(Nanos t) const;  // bits 0..4 (the controller adds bit 5)

  const AxisLimits& limits() const { return settings_.limits; }
  double targetDeg() const { return targetDeg_; }
  MotionProfile& profile() { return profile_; }
  const MotionProfile& profile() const { return profile_; }
  bool enabled() const { return enabled_; }
  bool faulted() const { return fault_; }

  // Commands at `now` (validated by the caller).
  void moveTo(Nanos now, double targetDeg);
  void stop(Nanos now, double accelDegPerS2);
  void setEnabled(Nanos now, bool on);
  void fault(Nanos now);  // following error: brake to rest at the axis' acceleration, bit 3
  void clearFault() { fault_ = false; }
  void restoreDefaults() { profile_ = MotionProfile{}; }

 private:
  struct Segment {
    Nanos acceptedAt{0};  // "in position" cannot come back before acceptedAt + dwell
    AxisTrajectory trajectory;
    double wobbleAmplitudeDeg = 0.0;
    double vibrationAmplitudeDeg = 0.0;
    double vibrationPhaseRad = 0.0;
  };
  // The ringing a new move of `trajectory` will leave (draws the phase only when it rings).
  void excite(Segment& segment);
  const Segment& segmentAt(Nanos t) const;
  void push(Segment segment);
  double wobbleDeg(const Segment& segment, Nanos t) const;
  Nanos windowEntry(const Segment& segment, double windowDeg) const;

  AxisServoSettings settings_;
  MotionProfile profile_;
  std::deque<Segment> history_;
  analysis::Random vibrationRandom_;
  double targetDeg_ = 0.0;
  bool enabled_ = false;
  bool fault_ = false;
};

struct TurntableSimSettings {
  std::string vendor = "StarBench";
  std::string model = "TT-2AX-SIM";
  std::string serial = "SIM0001";
  std::string firmware = "1.0.0";
  std::chrono::microseconds replyLatency{3000};    // below turntable_icd::kReplyTimeout
  std::chrono::microseconds resetLatency{150000};  // below turntable_icd::kResetTimeout (*RST)
  AxisServoSettings outer{AxisLimits{-180.0, 180.0}};
  AxisServoSettings inner{AxisLimits{-90.0, 90.0}};
  // The ICD's accuracy: outer -0.37" .. +0.08", inner -0.45" .. +0.34".
  std::vector<Harmonic> outerErrorHarmonics{{1, 1.0, 0.3}, {2, 0.55, 1.9}, {3, 0.25, 4.1}, {5, 0.1, 0.7}};
  double outerErrorMinArcsec = -0.37;
  double outerErrorMaxArcsec = 0.08;
  std::vector<Harmonic> innerErrorHarmonics{{1, 1.0, 2.2}, {2, 0.6, 0.4}, {4, 0.2, 5.3}, {6, 0.08, 1.1}};
  double innerErrorMinArcsec = -0.45;
  double innerErrorMaxArcsec = 0.34;
  // Each axis' vibration source is derived from it (AxisServoSettings::vibrationSeed is replaced).
  std::uint64_t seed = 0;

  // InvalidArgument naming the field.
  Status validate() const;
};

class TurntableSim final : public AsciiInstrument {
 public:
  explicit TurntableSim(TurntableSimSettings settings = {});

  void produce(Nanos now, std::vector<std::uint8_t>& out) override;
  void linkReset(Nanos now) override;

  // Physics for the bench truth and for tests.
  double trueAngleDeg(Axis axis, Nanos t) const;  // encoder frame + the repeatable error
  double encoderDeg(Axis axis, Nanos t) const;
  const AngleErrorModel& errorModel(Axis axis) const;
  const AxisServo& servo(Axis axis) const { return axes_[index(axis)]; }

  // Instrument-level faults. A following error at `at` (now or later): the axis brakes to rest,
  // bit 3 is set and AXn:POS is refused with 201 until AXn:CLR or *RST.
  void injectFollowingError(Axis axis, Nanos at);
  // The emergency-stop button: both axes brake at the maximum acceleration, bit 5 is set, motion
  // commands are refused with 203 until released. *RST cannot release it.
  void setEmergencyStop(bool pressed, Nanos now);

 private:
  static std::size_t index(Axis axis) { return axis == Axis::Outer ? 0 : 1; }
  // Applies the following errors due by `now` (also before replies leave and at a link reset).
  void advance(Nanos now) override;
  std::optional<Answer> answer(std::string_view line, Nanos now) override;
  std::string execute(const turntable_codec::Command& command, Nanos now, bool& isReset);

  TurntableSimSettings settings_;
  std::array<AxisServo, 2> axes_;
  std::array<AngleErrorModel, 2> errors_;
  std::array<std::vector<Nanos>, 2> pendingFaults_;
  bool emergencyStop_ = false;
  Nanos lastEventAt_{0};
};

}  // namespace sb::devices::sim
