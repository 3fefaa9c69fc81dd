// The simulated star simulator's command parser and state machine on hostile bytes.

#include "devices/sim/star_simulator_sim.h"

#include <cstddef>
#include <cstdint>

#include "sim_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sb::devices::sim::StarSimulatorSim device;
  sb::fuzz::driveWithBytes(device, data, size);
  return 0;
}
