#pragma once
// The two-axis turntable as the rest of the bench sees it (../shared/protocols/turntable.md).
//
// Lifecycle (every implementation, real or simulated):
//   Disconnected --connect()--> Ready (identified, both axes enabled, no fault)
//   Ready --move()--> Moving --in position and encoder inside window--> Ready
//   any state --axis fault / emergency stop--> Fault --clearFault()--> Ready
//   any state --disconnect() or a link that cannot be re-established--> Disconnected
// All calls are made from one thread (the runner's or the program's); none blocks forever:
// every exchange has a timeout and every wait has a deadline derived from the motion.

#include <chrono>
#include <optional>
#include <string>

#include "analysis/result.h"
#include "devices/clock.h"

namespace sb::devices {

enum class Axis : int { Outer = 1, Inner = 2 };

constexpr int axisNumber(Axis axis) {
  return static_cast<int>(axis);
}
constexpr const char* axisName(Axis axis) {
  return axis == Axis::Outer ? "outer" : "inner";
}

// AXn:STAT? bit field.
struct AxisStatus {
  bool enabled = false;
  bool moving = false;
  bool inPosition = false;
  bool fault = false;
  bool atLimit = false;
  bool emergencyStop = false;

  static AxisStatus fromBits(int bits) {
    return AxisStatus{(bits & 1) != 0, (bits & 2) != 0,  (bits & 4) != 0,
                      (bits & 8) != 0, (bits & 16) != 0, (bits & 32) != 0};
  }
  int bits() const {
    return (enabled ? 1 : 0) | (moving ? 2 : 0) | (inPosition ? 4 : 0) | (fault ? 8 : 0) |
           (atLimit ? 16 : 0) | (emergencyStop ? 32 : 0);
  }
  friend bool operator==(const AxisStatus&, const AxisStatus&) = default;
};

struct AxisLimits {
  double minDeg = 0.0;
  double maxDeg = 0.0;
  bool contains(double deg) const { return deg >= minDeg && deg <= maxDeg; }
};

struct MotionProfile {
  double rateDegPerS = 10.0;
  double accelDegPerS2 = 50.0;
  double windowDeg = 0.00005;
  std::chrono::milliseconds dwell{200};
};

// What one completed move reports, for the store's provenance.
struct AxisMoveReport {
  Axis axis = Axis::Outer;
  double targetDeg = 0.0;
  double encoderDeg = 0.0;  // AXn:POS? after "in position"
};

struct MoveReport {
  std::optional<AxisMoveReport> outer;
  std::optional<AxisMoveReport> inner;
  Nanos commandedAt{0};  // host clock when the (first) AXn:POS was accepted
  Nanos settledAt{0};    // host clock when every moved axis was in position and verified
  Nanos settleTime() const { return settledAt - commandedAt; }
};

class Turntable {
 public:
  virtual ~Turntable() = default;

  // Opens the link, identifies the controller (*IDN?) and enables both axes.
  virtual Status connect() = 0;
  virtual void disconnect() = 0;
  // The controller's *IDN? reply, as read at connect().
  virtual Result<std::string> identify() = 0;

  // Commands the given axes (absent = leave as is) and returns once every commanded axis reports
  // "in position" and its encoder reads inside the window of the target. A refused target, an axis
  // fault or a timeout is an error value naming the axis and the controller's code. A failed move
  // leaves nothing moving that the caller did not ask for: an axis already commanded when another
  // one failed is stopped (the error says so); target() then tells where each axis is going.
  virtual Result<MoveReport> move(std::optional<double> outerDeg, std::optional<double> innerDeg) = 0;

  virtual Result<double> position(Axis axis) = 0;  // encoder reading, AXn:POS?
  virtual Result<double> target(Axis axis) = 0;    // where the axis is going (at rest: is), AXn:TARG?
  virtual Result<AxisStatus> status(Axis axis) = 0;
  virtual Result<AxisLimits> limits(Axis axis) = 0;
  virtual Result<MotionProfile> profile(Axis axis) = 0;
  // Sets rate, acceleration, window and dwell (refused while the axis moves).
  virtual Status setProfile(Axis axis, const MotionProfile& profile) = 0;

  virtual Status stop() = 0;  // both axes, decelerate to rest
  virtual Status clearFault(Axis axis) = 0;

  // How often the link was lost and re-established since construction (a served instrument
  // taken over by another host, a pulled cable). Pure, so that a decorator (the limit guard) must
  // pass it on: a default of 0 there hid every reconnect from the runner's events.
  virtual std::uint64_t reconnects() const = 0;
  // How often the link was resynchronised since construction: a reply lost, late or garbled and
  // recovered (the exchange discarded its input and checked the identity again). Each one was a
  // fault on the line even though the command went through; the runner records it. Pure for the
  // same reason as reconnects().
  virtual std::uint64_t resyncs() const = 0;
};

}  // namespace sb::devices
