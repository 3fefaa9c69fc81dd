// The simulated turntable controller's command parser and state machine on hostile bytes.

#include "devices/sim/turntable_sim.h"

#include <cstddef>
#include <cstdint>

#include "sim_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sb::devices::sim::TurntableSim device;
  sb::fuzz::driveWithBytes(device, data, size);
  return 0;
}
