#pragma once
// The single-star simulator as the rest of the bench sees it (../shared/protocols/star-simulator.md).
//
// Lifecycle: Disconnected --connect()--> Ready (identified; lamp as it was)
//   Ready --setLamp(true) / setMagnitude / setBand--> Settling --"output stable"--> Stable
//   any --lamp failure (301) / over temperature (302)--> Fault --reset()--> Ready (lamp off)
// One thread calls; every exchange has a timeout.

#include <chrono>
#include <string>

#include "analysis/result.h"
#include "devices/clock.h"

namespace sb::devices {

struct SpectralBand {
  int loNm = 560;
  int hiNm = 820;
  friend bool operator==(const SpectralBand&, const SpectralBand&) = default;
};

// STAT? bit field.
struct StarSimulatorStatus {
  bool lampOn = false;
  bool outputStable = false;
  bool lampFailure = false;
  bool overTemperature = false;

  static StarSimulatorStatus fromBits(int bits) {
    return StarSimulatorStatus{(bits & 1) != 0, (bits & 2) != 0, (bits & 4) != 0, (bits & 8) != 0};
  }
  int bits() const {
    return (lampOn ? 1 : 0) | (outputStable ? 2 : 0) | (lampFailure ? 4 : 0) | (overTemperature ? 8 : 0);
  }
  friend bool operator==(const StarSimulatorStatus&, const StarSimulatorStatus&) = default;
};

// What the store records of the star simulator at each position.
struct StarSimulatorState {
  double magnitude = 4.0;
  SpectralBand band;
  StarSimulatorStatus status;
};

class StarSimulator {
 public:
  virtual ~StarSimulator() = default;

  virtual Status connect() = 0;
  virtual void disconnect() = 0;
  virtual Result<std::string> identify() = 0;

  virtual Status reset() = 0;                         // *RST: lamp off, defaults, faults cleared
  virtual Status setMagnitude(double magnitude) = 0;  // -1.00 .. 8.00
  virtual Result<double> magnitude() = 0;
  virtual Status setBand(SpectralBand band) = 0;
  virtual Result<SpectralBand> band() = 0;
  virtual Status setLamp(bool on) = 0;
  virtual Result<StarSimulatorStatus> status() = 0;
  virtual Result<StarSimulatorState> state() = 0;

  // Polls STAT? until "output stable" (ICD: 5.0 s at most) or the timeout; a lamp failure or
  // over temperature while waiting is an error value. Returns how long it waited.
  virtual Result<Nanos> waitStable(Nanos timeout) = 0;

  // How often the link was lost and re-established since construction (see Turntable).
  virtual std::uint64_t reconnects() const = 0;
  // How often the link was resynchronised since construction (see Turntable).
  virtual std::uint64_t resyncs() const = 0;
};

}  // namespace sb::devices
