// The simulated turntable controller's command parser and state machine on hostile bytes.

#include "devices/sim/turntable_sim.h"

#include <cstddef>
#include <cstdint>

#include "sim_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Copied from one constructed instance: every input starts from the same power-up state without
  // recomputing the angle-error model's extremes (milliseconds) each time.
  static const sb::devices::sim::TurntableSim prototype;
  sb::devices::sim::TurntableSim device = prototype;
  sb::fuzz::driveWithBytes(device, data, size);
  return 0;
}
