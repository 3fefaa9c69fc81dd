#pragma once
// The host drivers by name: what the bench file's `[turntable] driver = "..."` and
// `[star_simulator] driver = "..."` choose from. A new controller dialect is its codec, its driver
// and one registration line in standardDrivers() (docs/extending.md). No globals: the program
// builds the registry where it needs it and reads the names and factories from that value.

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "devices/clock.h"
#include "devices/star_simulator.h"
#include "devices/transport.h"
#include "devices/turntable.h"

namespace sb::devices {

// The driver of the two ASCII ICDs (turntable.md, star-simulator.md): TurntableDriver and
// StarSimulatorDriver. The bench file's default, and the dialect the simulated instruments speak.
inline constexpr std::string_view kIcdAsciiDriver = "icd-ascii";

// What the bench file sets for a driver, whatever its dialect; each factory maps it onto its
// driver's own options (a dialect without a reset command ignores resetTimeout).
struct DriverSettings {
  std::chrono::milliseconds replyTimeout{100};
  std::chrono::milliseconds resetTimeout{2500};
  int retries = 2;  // extra attempts of an idempotent query
};

// A factory owns nothing: it builds a driver that owns the transport and borrows the clock.
using TurntableFactory =
    std::function<std::unique_ptr<Turntable>(std::unique_ptr<ByteTransport>, Clock&, const DriverSettings&)>;
using StarSimulatorFactory = std::function<std::unique_ptr<StarSimulator>(std::unique_ptr<ByteTransport>,
                                                                          Clock&, const DriverSettings&)>;

class DriverRegistry {
 public:
  // A name registered twice is a programming error (std::invalid_argument): the second would
  // silently shadow the first.
  void addTurntable(std::string name, TurntableFactory factory);
  void addStarSimulator(std::string name, StarSimulatorFactory factory);

  // Null when no driver has that name.
  const TurntableFactory* turntable(std::string_view name) const;
  const StarSimulatorFactory* starSimulator(std::string_view name) const;

  // Sorted, for messages ("known: \"icd-ascii\", \"skeleton\"").
  std::vector<std::string> turntableNames() const;
  std::vector<std::string> starSimulatorNames() const;

 private:
  std::map<std::string, TurntableFactory, std::less<>> turntables_;
  std::map<std::string, StarSimulatorFactory, std::less<>> starSimulators_;
};

// Every driver this build has (devices/src/standard_drivers.cpp): the one place a new one is added.
DriverRegistry standardDrivers();

// `"a", "b"`: the names quoted, comma-separated, for a message.
std::string quotedList(const std::vector<std::string>& names);

}  // namespace sb::devices
