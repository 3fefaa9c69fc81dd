// RealTimePacer on two injected clocks: the "wall" is a SimulatedClock too, so the test reads how
// long the pacer slept instead of waiting for it.

#include "devices/real_time_pacer.h"

#include <gtest/gtest.h>

#include <chrono>

namespace sb::devices {
namespace {

using namespace std::chrono_literals;

TEST(RealTimePacer, HoldsAFiveHertzSimulatedSensorToOneFramePerWallPeriod) {
  SimulatedClock simulated(Nanos{5s});  // the two time lines need not share an epoch
  SimulatedClock wall(Nanos{1h});
  RealTimePacer pacer(simulated, wall);
  pacer.pace();  // the first frame sets the origin and is shown at once
  EXPECT_EQ(wall.now(), Nanos{1h});
  for (int frame = 1; frame <= 10; ++frame) {
    simulated.sleepFor(200ms);  // what the simulated sensor's next() costs: no wall time at all
    pacer.pace();
    EXPECT_EQ(wall.now(), Nanos{1h} + frame * Nanos{200ms}) << "frame " << frame;
  }
}

TEST(RealTimePacer, NeverSleepsWhenTheWallIsAheadAndThenCatchesUp) {
  SimulatedClock simulated;
  SimulatedClock wall;
  RealTimePacer pacer(simulated, wall);
  pacer.pace();
  wall.sleepFor(500ms);  // a slow terminal
  simulated.sleepFor(200ms);
  pacer.pace();
  EXPECT_EQ(wall.now(), Nanos{500ms});
  simulated.sleepFor(200ms);
  pacer.pace();
  EXPECT_EQ(wall.now(), Nanos{500ms});  // 400 ms of frames, 500 ms passed: still no sleep
  simulated.sleepFor(200ms);
  pacer.pace();
  EXPECT_EQ(wall.now(), Nanos{600ms});  // back on the common time line, not 200 ms behind it
}

}  // namespace
}  // namespace sb::devices
