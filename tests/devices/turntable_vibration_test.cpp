// The simulated payload's ringing after a move (AxisServoSettings::vibration*): its envelope from
// the move's acceleration and decay time, unseen by the encoder, seeded, and off by default.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "devices/sim/turntable_sim.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

AxisServo ringingServo(std::uint64_t seed, double arcsecPerDegS2 = 0.36) {
  AxisServoSettings s;
  s.vibrationArcsecPerDegS2 = arcsecPerDegS2;  // x 50 deg/s^2 = 18 arcsec = 0.005 deg
  s.vibrationTau = 200ms;
  s.vibrationFrequencyHz = 3.0;
  s.vibrationSeed = seed;
  AxisServo servo(s);
  servo.setEnabled(Nanos{0}, true);
  servo.profile().accelDegPerS2 = 50.0;
  servo.moveTo(Nanos{1s}, 1.0);
  return servo;
}

TEST(TurntableVibration, DecaysFromTheMovesAccelerationAndTheEncoderDoesNotSeeIt) {
  const AxisServo servo = ringingServo(7);
  // A 1 deg move at 10 deg/s and 50 deg/s^2 ends 0.3 s after it starts.
  const Nanos end = Nanos{1s} + std::chrono::duration_cast<Nanos>(std::chrono::duration<double>(0.3));
  double peakEarly = 0.0, peakLate = 0.0;
  for (int ms = 0; ms < 400; ++ms) {
    peakEarly =
        std::max(peakEarly, std::fabs(servo.vibrationDegAt(end + Nanos{std::chrono::milliseconds(ms)})));
    peakLate = std::max(peakLate,
                        std::fabs(servo.vibrationDegAt(end + Nanos{std::chrono::milliseconds(1000 + ms)})));
  }
  EXPECT_LE(peakEarly, 0.005 + 1e-12);
  EXPECT_GT(peakEarly, 0.005 * std::exp(-0.4 / 0.2));         // at least one crest within 400 ms
  EXPECT_LE(peakLate, 0.005 * std::exp(-1.0 / 0.2) + 1e-12);  // the envelope 1 s on
  EXPECT_EQ(servo.vibrationDegAt(Nanos{1s} + 100ms), 0.0);    // nothing while moving
  const AxisServo still = ringingServo(7, 0.0);               // the same move without the ringing
  for (const auto dt : {0ms, 50ms, 120ms, 700ms}) {
    EXPECT_EQ(servo.encoderDegAt(end + dt), still.encoderDegAt(end + dt));  // the encoder reads the frame
    EXPECT_EQ(still.vibrationDegAt(end + dt), 0.0);
  }
}

TEST(TurntableVibration, TheSameSeedRingsAlikeAnotherDoesNot) {
  const Nanos t = Nanos{2s};
  EXPECT_EQ(ringingServo(7).vibrationDegAt(t), ringingServo(7).vibrationDegAt(t));
  EXPECT_NE(ringingServo(7).vibrationDegAt(t), ringingServo(8).vibrationDegAt(t));
}

TEST(TurntableVibration, OffByDefaultTheTrueAngleIsTheFramesAsBefore) {
  TurntableSim sim;  // default settings: no vibration
  EXPECT_EQ(sim.servo(Axis::Outer).vibrationDegAt(Nanos{5s}), 0.0);
  TurntableSimSettings bad;
  bad.outer.vibrationArcsecPerDegS2 = -1.0;
  EXPECT_FALSE(bad.validate());
}

}  // namespace
}  // namespace sb::devices::sim
