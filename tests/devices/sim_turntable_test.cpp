// The simulated turntable against turntable.md, through its bytes, and its motion physics.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "devices/sim/turntable_sim.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

constexpr Nanos ms(double v) {
  return Nanos{static_cast<Nanos::rep>(v * 1e6)};
}

// Sends one line at `now` and returns the reply, advancing `now` to when it was due.
class Host {
 public:
  explicit Host(SimulatedInstrument& instrument) : instrument_(instrument) {}
  std::string send(const std::string& line) {
    sendRaw(line + "\n");
    return reply();
  }
  void sendRaw(const std::string& bytes) {
    instrument_.receive(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), now);
  }
  std::string reply() {
    const auto due = instrument_.nextOutputAt();
    if (!due) return "<no reply>";
    lastLatency = *due - now;
    now = std::max(now, *due);
    std::vector<std::uint8_t> out;
    instrument_.produce(now, out);
    return std::string(out.begin(), out.end());
  }
  void at(Nanos t) { now = t; }
  Nanos now{0};
  Nanos lastLatency{0};

 private:
  SimulatedInstrument& instrument_;
};

class TurntableSimTest : public ::testing::Test {
 protected:
  TurntableSim sim;
  Host host{sim};
  void enableBoth() {
    ASSERT_EQ(host.send("AX1:ENAB ON"), "OK\r\n");
    ASSERT_EQ(host.send("AX2:ENAB ON"), "OK\r\n");
  }
  double position(int axis) { return std::stod(host.send("AX" + std::to_string(axis) + ":POS?")); }
  int status(int axis) { return std::stoi(host.send("AX" + std::to_string(axis) + ":STAT?")); }
};

TEST_F(TurntableSimTest, IdentityAndPowerUpState) {
  EXPECT_EQ(host.send("*IDN?"), "StarBench,TT-2AX-SIM,SIM0001,1.0.0\r\n");
  EXPECT_GT(host.lastLatency, Nanos{0});
  EXPECT_LT(host.lastLatency, 50ms);
  for (int axis : {1, 2}) {
    const std::string ax = "AX" + std::to_string(axis);
    EXPECT_EQ(host.send(ax + ":STAT?"), "0\r\n");
    EXPECT_EQ(host.send(ax + ":POS?"), "0.000000\r\n");
    EXPECT_EQ(host.send(ax + ":TARG?"), "0.000000\r\n");
    EXPECT_EQ(host.send(ax + ":RATE?"), "10.0000\r\n");
    EXPECT_EQ(host.send(ax + ":ACC?"), "50.0000\r\n");
    EXPECT_EQ(host.send(ax + ":WIN?"), "0.000050\r\n");
    EXPECT_EQ(host.send(ax + ":DWEL?"), "200\r\n");
  }
  EXPECT_EQ(host.send("AX1:LIM?"), "-180.0000,180.0000\r\n");
  EXPECT_EQ(host.send("AX2:LIM?"), "-90.0000,90.0000\r\n");
  EXPECT_EQ(host.send("SYST:ERR?"), "0,\"No error\"\r\n");
}

TEST_F(TurntableSimTest, SyntaxErrorsAreQueuedWithTheirCodes) {
  EXPECT_EQ(host.send("FOO"), "ERR -100,\"Command error\"\r\n");
  EXPECT_EQ(host.send("AX3:POS?"), "ERR -100,\"Command error\"\r\n");
  EXPECT_EQ(host.send("AX1:POS 1;AX2:POS 1"), "ERR -100,\"Command error\"\r\n");
  EXPECT_EQ(host.send("AX1:POS"), "ERR -108,\"Parameter not allowed\"\r\n");
  EXPECT_EQ(host.send("AX1:POS? 3"), "ERR -108,\"Parameter not allowed\"\r\n");
  EXPECT_EQ(host.send("AX1:POS nan"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:POS inf"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:POS 1e999"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send(std::string(300, 'A')), "ERR -100,\"Command error\"\r\n");
  const char* expected[] = {
      "-100,\"Command error\"",         "-100,\"Command error\"",         "-100,\"Command error\"",
      "-108,\"Parameter not allowed\"", "-108,\"Parameter not allowed\"", "-222,\"Data out of range\"",
      "-222,\"Data out of range\"",     "-222,\"Data out of range\"",     "-100,\"Command error\""};
  for (const char* e : expected) EXPECT_EQ(host.send("SYST:ERR?"), std::string(e) + "\r\n");
  EXPECT_EQ(host.send("SYST:ERR?"), "0,\"No error\"\r\n");
}

TEST_F(TurntableSimTest, EmptyLinesGetNoReplyAndCrIsIgnoredAndCaseDoesNotMatter) {
  host.sendRaw("\n\r\n");
  EXPECT_FALSE(sim.nextOutputAt().has_value());
  EXPECT_EQ(host.send("*idn?\r"), "StarBench,TT-2AX-SIM,SIM0001,1.0.0\r\n");
  EXPECT_EQ(host.send("ax1:rate?"), "10.0000\r\n");
}

TEST_F(TurntableSimTest, SeveralCommandsInOneWriteAreAnsweredInOrder) {
  host.sendRaw("AX1:RATE?\nAX1:ACC?\nAX1:DWEL?\n");
  std::string all;
  while (sim.nextOutputAt()) all += host.reply();
  EXPECT_EQ(all, "10.0000\r\n50.0000\r\n200\r\n");
}

TEST_F(TurntableSimTest, ErrorQueueOverflowReplacesTheNewestEntry) {
  for (int i = 0; i < 20; ++i) ASSERT_EQ(host.send("BAD"), "ERR -100,\"Command error\"\r\n");
  for (int i = 0; i < 15; ++i) ASSERT_EQ(host.send("SYST:ERR?"), "-100,\"Command error\"\r\n") << i;
  EXPECT_EQ(host.send("SYST:ERR?"), "-350,\"Error queue overflow\"\r\n");
  EXPECT_EQ(host.send("SYST:ERR?"), "0,\"No error\"\r\n");
}

TEST_F(TurntableSimTest, PositionMoveIsRefusedWhileDisabled) {
  EXPECT_EQ(host.send("AX1:POS 5"), "ERR 202,\"Axis not enabled\"\r\n");
  EXPECT_EQ(host.send("AX1:TARG?"), "0.000000\r\n");
  EXPECT_EQ(host.send("SYST:ERR?"), "202,\"Axis not enabled\"\r\n");
}

TEST_F(TurntableSimTest, SettingsAndTheirRanges) {
  EXPECT_EQ(host.send("AX1:RATE 0"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:RATE 50.001"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:RATE 50"), "OK\r\n");
  EXPECT_EQ(host.send("AX1:RATE?"), "50.0000\r\n");
  EXPECT_EQ(host.send("AX2:ACC 200.5"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX2:ACC 200"), "OK\r\n");
  EXPECT_EQ(host.send("AX2:ACC?"), "200.0000\r\n");
  EXPECT_EQ(host.send("AX1:WIN 0"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:WIN 1.5"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:WIN 0.0001"), "OK\r\n");
  EXPECT_EQ(host.send("AX1:WIN?"), "0.000100\r\n");
  EXPECT_EQ(host.send("AX1:DWEL 10001"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:DWEL -1"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:DWEL 0"), "OK\r\n");
  EXPECT_EQ(host.send("AX1:DWEL?"), "0\r\n");
  EXPECT_EQ(host.send("AX2:RATE?"), "10.0000\r\n");  // the other axis is untouched
}

TEST_F(TurntableSimTest, EnableSetsBitZeroAndInPositionComesAfterTheDwell) {
  EXPECT_EQ(host.send("AX1:ENAB ON"), "OK\r\n");
  EXPECT_EQ(status(1), 1);
  host.at(ms(250));
  EXPECT_EQ(status(1), 5);
  EXPECT_EQ(host.send("AX1:ENAB OFF"), "OK\r\n");
  EXPECT_EQ(status(1), 0);
}

TEST_F(TurntableSimTest, TrapezoidMoveFollowsTheRateAndAccelerationLimits) {
  enableBoth();
  host.at(ms(1000));
  const Nanos t0 = host.now;
  ASSERT_EQ(host.send("AX1:POS 10"), "OK\r\n");
  EXPECT_EQ(status(1), 3);  // enabled, moving
  // rate 10 deg/s, acc 50 deg/s^2: 0.2 s ramp (1 deg), 0.8 s at 10 deg/s, 0.2 s ramp.
  const AxisServo& axis = sim.servo(Axis::Outer);
  EXPECT_NEAR(axis.servoDegAt(t0 + ms(100)), 0.25, 1e-9);
  EXPECT_NEAR(axis.servoDegAt(t0 + ms(600)), 5.0, 1e-9);
  EXPECT_NEAR(axis.servoDegAt(t0 + ms(1100)), 9.75, 1e-9);
  host.at(t0 + ms(600));
  EXPECT_NEAR(position(1), 5.0, 1e-5);
  // No teleporting: speed and acceleration never exceed their limits.
  double previous = axis.servoDegAt(t0);
  double previousV = 0.0;
  for (int i = 1; i <= 1300; ++i) {
    const double p = axis.servoDegAt(t0 + ms(i));
    const double v = (p - previous) / 1e-3;
    EXPECT_LE(std::abs(v), 10.0 + 1e-6) << i;
    EXPECT_LE(std::abs(v - previousV), 50.0 * 1e-3 + 0.06) << i;  // wobble adds a little
    EXPECT_LE(p, 10.0 + 0.0002) << i;
    previous = p;
    previousV = v;
  }
  host.at(t0 + ms(1190));
  EXPECT_EQ(status(1) & 2, 2);
  host.at(t0 + ms(1400));  // stopped, settling / dwelling
  EXPECT_EQ(status(1), 1);
  host.at(t0 + ms(1500));
  EXPECT_EQ(status(1), 5);
  EXPECT_NEAR(position(1), 10.0, 0.00005);
  EXPECT_EQ(host.send("AX1:TARG?"), "10.000000\r\n");
}

TEST_F(TurntableSimTest, ShortMoveIsATriangle) {
  enableBoth();
  const Nanos t0 = host.now;
  ASSERT_EQ(host.send("AX2:POS 0.5"), "OK\r\n");
  const AxisServo& axis = sim.servo(Axis::Inner);
  EXPECT_NEAR(axis.servoDegAt(t0 + ms(100)), 0.25, 1e-9);  // peak 5 deg/s at 0.1 s
  EXPECT_TRUE(axis.movingAt(t0 + ms(199)));
  EXPECT_FALSE(axis.movingAt(t0 + ms(201)));
}

TEST_F(TurntableSimTest, RetargetWhileMovingBrakesWithoutTeleportingAndReachesTheNewTarget) {
  enableBoth();
  const Nanos t0 = host.now;
  ASSERT_EQ(host.send("AX1:POS 10"), "OK\r\n");
  host.at(t0 + ms(600));  // at 5 deg, 10 deg/s
  ASSERT_EQ(host.send("AX1:POS 2"), "OK\r\n");
  EXPECT_EQ(host.send("AX1:TARG?"), "2.000000\r\n");
  const AxisServo& axis = sim.servo(Axis::Outer);
  double maxDeg = 0.0;
  double previous = axis.servoDegAt(t0 + ms(600));
  for (int i = 601; i < 2600; ++i) {
    const double p = axis.servoDegAt(t0 + ms(i));
    EXPECT_LE(std::abs(p - previous), 10.0 * 1e-3 + 1e-9) << i;
    maxDeg = std::max(maxDeg, p);
    previous = p;
  }
  EXPECT_NEAR(maxDeg, 6.0, 1e-6);  // braking from 10 deg/s at 50 deg/s^2 takes exactly 1 deg
  host.at(t0 + ms(2600));
  EXPECT_EQ(status(1), 5);
  EXPECT_NEAR(position(1), 2.0, 0.00005);
}

TEST_F(TurntableSimTest, InPositionDropsWhenANewTargetIsAccepted) {
  enableBoth();
  host.at(ms(500));
  ASSERT_EQ(status(1), 5);
  ASSERT_EQ(host.send("AX1:POS 0"), "OK\r\n");  // the same target still restarts the dwell
  EXPECT_EQ(status(1), 1);
  host.at(ms(750));
  EXPECT_EQ(status(1), 5);
}

TEST_F(TurntableSimTest, EncoderStaysInsideTheWindowOnceInPosition) {
  enableBoth();
  ASSERT_EQ(host.send("AX1:POS 3.21234"), "OK\r\n");
  const Nanos start = host.now;
  Nanos inPositionAt{0};
  for (int i = 0; i < 3000 && inPositionAt == Nanos{0}; ++i) {
    host.at(start + ms(i));
    if (sim.servo(Axis::Outer).statusAt(host.now).inPosition) inPositionAt = host.now;
  }
  ASSERT_NE(inPositionAt, Nanos{0});
  for (int i = 0; i < 2000; ++i) {
    EXPECT_LE(std::abs(sim.encoderDeg(Axis::Outer, inPositionAt + ms(i)) - 3.21234), 0.00005 + 1e-12);
  }
  host.at(inPositionAt + ms(5000));
  EXPECT_EQ(host.send("AX1:POS?"), "3.212340\r\n");
}

TEST_F(TurntableSimTest, StopDeceleratesToRestAndTargetBecomesThePositionAtRest) {
  enableBoth();
  const Nanos t0 = host.now;
  ASSERT_EQ(host.send("AX1:POS 10"), "OK\r\n");
  host.at(t0 + ms(600));
  ASSERT_EQ(host.send("AX1:STOP"), "OK\r\n");
  EXPECT_EQ(status(1) & 2, 2);  // still decelerating
  EXPECT_EQ(host.send("AX1:TARG?"), "6.000000\r\n");
  host.at(t0 + ms(1200));
  EXPECT_EQ(status(1), 5);
  EXPECT_NEAR(position(1), 6.0, 0.00005);
  // STOP stops both axes.
  ASSERT_EQ(host.send("AX1:POS -10"), "OK\r\n");
  ASSERT_EQ(host.send("AX2:POS -10"), "OK\r\n");
  host.at(host.now + ms(300));
  ASSERT_EQ(host.send("STOP"), "OK\r\n");
  host.at(host.now + ms(600));
  EXPECT_EQ(status(1) & 2, 0);
  EXPECT_EQ(status(2) & 2, 0);
  EXPECT_GT(position(2), -10.0 + 1.0);
}

TEST_F(TurntableSimTest, ProfileChangesAndDisableAreRefusedWhileMoving) {
  enableBoth();
  ASSERT_EQ(host.send("AX1:POS 20"), "OK\r\n");
  EXPECT_EQ(host.send("AX1:RATE 5"), "ERR 204,\"Not allowed while moving\"\r\n");
  EXPECT_EQ(host.send("AX1:ACC 5"), "ERR 204,\"Not allowed while moving\"\r\n");
  EXPECT_EQ(host.send("AX1:ENAB OFF"), "ERR 204,\"Not allowed while moving\"\r\n");
  EXPECT_EQ(host.send("AX1:WIN 0.001"), "OK\r\n");
  EXPECT_EQ(host.send("AX1:DWEL 100"), "OK\r\n");
  EXPECT_EQ(host.send("AX2:RATE 5"), "OK\r\n");  // the other axis stands
  EXPECT_EQ(host.send("AX1:RATE?"), "10.0000\r\n");
  host.at(host.now + ms(3000));
  EXPECT_EQ(host.send("AX1:RATE 5"), "OK\r\n");
  EXPECT_EQ(host.send("SYST:ERR?"), "204,\"Not allowed while moving\"\r\n");
}

TEST_F(TurntableSimTest, TargetsOutsideTheSoftwareLimitsAreRefusedAndLimitsAreReachable) {
  enableBoth();
  EXPECT_EQ(host.send("AX1:POS 180.001"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:POS -181"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX2:POS 90.5"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("AX1:TARG?"), "0.000000\r\n");
  EXPECT_EQ(host.send("AX2:RATE 50"), "OK\r\n");
  EXPECT_EQ(host.send("AX2:POS -90"), "OK\r\n");
  host.at(host.now + ms(3500));
  EXPECT_EQ(status(2), 1 | 4 | 16);
  EXPECT_EQ(host.send("AX2:POS?"), "-90.000000\r\n");
  EXPECT_EQ(status(1) & 16, 0);
}

TEST_F(TurntableSimTest, FollowingErrorStopsTheAxisUntilCleared) {
  enableBoth();
  const Nanos t0 = host.now;
  ASSERT_EQ(host.send("AX1:POS 10"), "OK\r\n");
  sim.injectFollowingError(Axis::Outer, t0 + ms(600));
  host.at(t0 + ms(700));
  EXPECT_EQ(status(1) & 8, 8);
  host.at(t0 + ms(1500));
  EXPECT_EQ(status(1), 1 | 8);  // at rest, in fault, never "in position"
  EXPECT_NEAR(position(1), 6.0, 0.00005);
  EXPECT_EQ(host.send("AX1:POS 1"), "ERR 201,\"Axis in fault\"\r\n");
  EXPECT_EQ(host.send("AX2:POS 1"), "OK\r\n");  // the other axis is fine
  EXPECT_EQ(host.send("AX1:CLR"), "OK\r\n");
  EXPECT_EQ(status(1) & 8, 0);
  EXPECT_EQ(host.send("AX1:POS 1"), "OK\r\n");
  sim.injectFollowingError(Axis::Outer, host.now);
  EXPECT_EQ(host.send("AX1:POS 2"), "ERR 201,\"Axis in fault\"\r\n");
  EXPECT_EQ(host.send("*RST"), "OK\r\n");
  EXPECT_EQ(status(1) & 8, 0);
}

TEST_F(TurntableSimTest, EmergencyStopRefusesMotionUntilReleased) {
  enableBoth();
  ASSERT_EQ(host.send("AX1:POS 10"), "OK\r\n");
  host.at(host.now + ms(300));
  sim.setEmergencyStop(true, host.now);
  EXPECT_EQ(status(1) & 32, 32);
  EXPECT_EQ(host.send("AX1:POS 3"), "ERR 203,\"Emergency stop\"\r\n");
  host.at(host.now + ms(1000));
  EXPECT_EQ(status(1) & 2, 0);
  EXPECT_EQ(host.send("*RST"), "OK\r\n");  // *RST cannot release the button
  EXPECT_EQ(status(2) & 32, 32);
  sim.setEmergencyStop(false, host.now);
  EXPECT_EQ(status(1) & 32, 0);
  EXPECT_EQ(host.send("AX1:POS 3"), "OK\r\n");
}

TEST_F(TurntableSimTest, ResetRestoresDefaultsKeepsPositionsAndEnableAndClearsTheQueue) {
  enableBoth();
  ASSERT_EQ(host.send("AX1:RATE 20"), "OK\r\n");
  ASSERT_EQ(host.send("AX2:WIN 0.01"), "OK\r\n");
  ASSERT_EQ(host.send("AX1:POS 4"), "OK\r\n");
  host.at(host.now + ms(2000));
  ASSERT_EQ(host.send("BAD"), "ERR -100,\"Command error\"\r\n");
  EXPECT_EQ(host.send("*RST"), "OK\r\n");
  EXPECT_LT(host.lastLatency, 2s);
  EXPECT_EQ(host.send("SYST:ERR?"), "0,\"No error\"\r\n");
  EXPECT_EQ(host.send("AX1:RATE?"), "10.0000\r\n");
  EXPECT_EQ(host.send("AX2:WIN?"), "0.000050\r\n");
  EXPECT_EQ(host.send("AX1:POS?"), "4.000000\r\n");
  EXPECT_EQ(status(1) & 1, 1);
}

TEST_F(TurntableSimTest, ResetWhileMovingStopsTheAxes) {
  enableBoth();
  ASSERT_EQ(host.send("AX1:POS 100"), "OK\r\n");
  host.at(host.now + ms(500));
  ASSERT_EQ(host.send("*RST"), "OK\r\n");
  host.at(host.now + ms(1000));
  EXPECT_EQ(status(1) & 2, 0);
  EXPECT_LT(position(1), 10.0);
  EXPECT_EQ(host.send("AX1:TARG?"), host.send("AX1:POS?"));
}

TEST_F(TurntableSimTest, LinkResetForgetsRepliesNotYetSent) {
  host.sendRaw("*IDN?\n");
  sim.linkReset(host.now);
  EXPECT_FALSE(sim.nextOutputAt().has_value());
  host.sendRaw("*ID");
  sim.linkReset(host.now);
  EXPECT_EQ(host.send("AX1:POS?"), "0.000000\r\n");
}

TEST(AngleErrorModel, SpansExactlyTheIcdAccuracyOverEachRange) {
  TurntableSim sim;
  struct Case {
    Axis axis;
    double lo, hi, minArcsec, maxArcsec;
  };
  for (const Case& c : {Case{Axis::Outer, -180, 180, -0.37, 0.08}, Case{Axis::Inner, -90, 90, -0.45, 0.34}}) {
    double minSeen = 1e9;
    double maxSeen = -1e9;
    constexpr int kSteps = 400000;
    for (int i = 0; i <= kSteps; ++i) {
      const double a = c.lo + (c.hi - c.lo) * i / kSteps;
      const double e = sim.errorModel(c.axis).errorDeg(a) * 3600.0;
      minSeen = std::min(minSeen, e);
      maxSeen = std::max(maxSeen, e);
    }
    EXPECT_NEAR(minSeen, c.minArcsec, 1e-6);
    EXPECT_NEAR(maxSeen, c.maxArcsec, 1e-6);
    EXPECT_GE(minSeen, c.minArcsec - 1e-12);
    EXPECT_LE(maxSeen, c.maxArcsec + 1e-12);
  }
}

TEST_F(TurntableSimTest, TrueAngleCarriesTheRepeatableErrorTheEncoderDoesNot) {
  enableBoth();
  ASSERT_EQ(host.send("AX1:POS 33.3"), "OK\r\n");
  host.at(host.now + ms(6000));
  const double first = sim.trueAngleDeg(Axis::Outer, host.now);
  EXPECT_NEAR(first - sim.encoderDeg(Axis::Outer, host.now), sim.errorModel(Axis::Outer).errorDeg(33.3),
              1e-12);
  ASSERT_EQ(host.send("AX1:POS -20"), "OK\r\n");
  host.at(host.now + ms(8000));
  ASSERT_EQ(host.send("AX1:POS 33.3"), "OK\r\n");
  host.at(host.now + ms(8000));
  EXPECT_EQ(sim.trueAngleDeg(Axis::Outer, host.now), first);
  EXPECT_NE(first, 33.3);
}

TEST(AxisTrajectory, FromMovingTowardsANearTargetBrakesThenComesBack) {
  // 10 deg/s towards +, target 0.5 deg ahead: braking needs 1 deg, so 0.5 deg overshoot.
  const auto t = AxisTrajectory::toTarget(Nanos{0}, 0.0, 10.0, 0.5, 10.0, 50.0);
  double maxDeg = -1.0;
  for (int i = 0; i < 2000; ++i) maxDeg = std::max(maxDeg, t.positionAt(ms(i)));
  EXPECT_NEAR(maxDeg, 1.0, 1e-9);
  EXPECT_EQ(t.finalDeg(), 0.5);
  EXPECT_NEAR(t.positionAt(t.end() - Nanos{1}), 0.5, 1e-9);
  EXPECT_EQ(t.velocityAt(t.end()), 0.0);
}

TEST(TurntableSimSettings, RefusesBadSettingsNamingTheField) {
  TurntableSimSettings settings;
  settings.replyLatency = std::chrono::milliseconds(60);
  auto ok = settings.validate();
  ASSERT_FALSE(ok);
  EXPECT_NE(ok.error().message.find("replyLatency"), std::string::npos);
  settings = {};
  settings.inner.limits = AxisLimits{10, -10};
  EXPECT_FALSE(settings.validate());
  EXPECT_THROW(TurntableSim{settings}, std::invalid_argument);
}

}  // namespace
}  // namespace sb::devices::sim
