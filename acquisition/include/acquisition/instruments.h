#pragma once
// The three instruments and the time line a campaign runs on, as the runner borrows them.
// Interfaces only: the runner never learns whether an instrument is a driver on real hardware
// or a simulated one (configuration decides, in the program's wiring).

#include "devices/clock.h"
#include "devices/star_sensor_link.h"
#include "devices/star_simulator.h"
#include "devices/turntable.h"

namespace sb::acq {

// Everything borrowed; the program owns the instruments and the clock and keeps them alive for
// as long as the runner that borrows them. The clock must be the one the drivers stamp their
// MoveReport and ReceivedFrame times with, so settle instants and arrivals share one time line.
struct Instruments {
  devices::Turntable& turntable;
  devices::StarSimulator& starSimulator;
  devices::StarSensorLink& sensor;
  devices::Clock& clock;
};

}  // namespace sb::acq
