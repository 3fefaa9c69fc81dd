// The drivers a bench file can name. A new controller dialect adds one line here (docs/extending.md).

#include "devices/driver_registry.h"
#include "devices/skeleton_turntable_driver.h"
#include "devices/star_simulator_driver.h"
#include "devices/turntable_driver.h"

namespace sb::devices {
namespace {

std::unique_ptr<Turntable> makeIcdTurntable(std::unique_ptr<ByteTransport> transport, Clock& clock,
                                            const DriverSettings& settings) {
  TurntableDriverOptions options;
  options.replyTimeout = settings.replyTimeout;
  options.resetTimeout = settings.resetTimeout;
  options.queryRetries = settings.retries;
  return std::make_unique<TurntableDriver>(std::move(transport), clock, options);
}

std::unique_ptr<StarSimulator> makeIcdStarSimulator(std::unique_ptr<ByteTransport> transport, Clock& clock,
                                                    const DriverSettings& settings) {
  StarSimulatorDriverOptions options;
  options.replyTimeout = settings.replyTimeout;
  options.queryRetries = settings.retries;
  return std::make_unique<StarSimulatorDriver>(std::move(transport), clock, options);
}

}  // namespace

DriverRegistry standardDrivers() {
  DriverRegistry drivers;
  drivers.addTurntable(std::string(kIcdAsciiDriver), makeIcdTurntable);
  drivers.addStarSimulator(std::string(kIcdAsciiDriver), makeIcdStarSimulator);
  drivers.addTurntable(std::string(kSkeletonTurntableDriver), makeSkeletonTurntable);
  return drivers;
}

}  // namespace sb::devices
