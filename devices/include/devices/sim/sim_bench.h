#pragma once
// The simulated bench: one physical truth shared by its instruments. SimBench owns the simulated
// turntable and star simulator and answers BenchTruth from them (the frames' true angles from the
// turntable's motion and error model, the light from the star simulator), so the simulated sensor,
// built by the caller on this truth and attached here, sees exactly what was commanded.
//
// Ownership: SimBench owns every instrument (the sensor too, once attached) and borrows the clock.
// Threading: in-process (LoopbackTransport) everything runs on one thread. When the instruments
// are served from several threads (instrument_server.h), every call into any of them, and into
// the truth, is made under mutex(): the sensor's exposures read the turntable's state.

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "devices/clock.h"
#include "devices/sim/bench_truth.h"
#include "devices/sim/instrument.h"
#include "devices/sim/star_simulator_sim.h"
#include "devices/sim/turntable_sim.h"

namespace sb::devices::sim {

struct SimBenchSettings {
  // The bench's seed; each instrument's own seed is derived from it (instrumentSeed()), so one
  // number reproduces the whole bench.
  std::uint64_t seed = 1;
  TurntableSimSettings turntable;
  StarSimulatorSimSettings
      starSimulator;  // its seed field is replaced by instrumentSeed(kStarSimulatorStream)

  Status validate() const;
};

// The instruments a bench serves, by the names `starbench sim --json` reports.
struct NamedInstrument {
  std::string name;  // "turntable", "star_simulator", "sensor"
  SimulatedInstrument* instrument = nullptr;
};

class SimBench final : public BenchTruth {
 public:
  static constexpr std::uint64_t kTurntableStream = 1;
  static constexpr std::uint64_t kStarSimulatorStream = 2;
  static constexpr std::uint64_t kSensorStream = 3;

  // Throws std::invalid_argument (setup) when the settings do not validate.
  SimBench(SimBenchSettings settings, Clock& clock);
  ~SimBench() override;
  SimBench(const SimBench&) = delete;
  SimBench& operator=(const SimBench&) = delete;

  TurntableSim& turntable() { return *turntable_; }
  StarSimulatorSim& starSimulator() { return *starSimulator_; }
  Clock& clock() { return clock_; }
  const SimBenchSettings& settings() const { return settings_; }
  std::uint64_t instrumentSeed(std::uint64_t stream) const;

  FrameAngles trueAngles(Nanos t) const override;
  StarLight starLight(Nanos t) const override;

  // The simulated sensor (of any type; it reads this bench as its BenchTruth). Replaces a sensor
  // attached before; returns the one now owned.
  SimulatedInstrument& attachSensor(std::unique_ptr<SimulatedInstrument> sensor);
  SimulatedInstrument* sensor() { return sensor_.get(); }

  // turntable, star_simulator, and sensor if attached.
  std::vector<NamedInstrument> instruments();

  std::mutex& mutex() { return mutex_; }

 private:
  SimBenchSettings settings_;
  Clock& clock_;
  std::unique_ptr<TurntableSim> turntable_;
  std::unique_ptr<StarSimulatorSim> starSimulator_;
  std::unique_ptr<SimulatedInstrument> sensor_;
  std::mutex mutex_;
};

}  // namespace sb::devices::sim
