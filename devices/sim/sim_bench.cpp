// The simulated bench's shared truth.

#include "devices/sim/sim_bench.h"

#include <stdexcept>
#include <utility>

#include "analysis/random.h"

namespace sb::devices::sim {

Status SimBenchSettings::validate() const {
  if (auto ok = turntable.validate(); !ok) return ok;
  return starSimulator.validate();
}

namespace {
SimBenchSettings checked(SimBenchSettings settings) {
  if (auto ok = settings.validate(); !ok) throw std::invalid_argument(ok.error().message);
  return settings;
}
}  // namespace

SimBench::SimBench(SimBenchSettings settings, Clock& clock)
    : settings_(checked(std::move(settings))), clock_(clock) {
  settings_.starSimulator.seed = instrumentSeed(kStarSimulatorStream);
  settings_.turntable.seed = instrumentSeed(kTurntableStream);
  turntable_ = std::make_unique<TurntableSim>(settings_.turntable);
  starSimulator_ = std::make_unique<StarSimulatorSim>(settings_.starSimulator);
}

SimBench::~SimBench() = default;

std::uint64_t SimBench::instrumentSeed(std::uint64_t stream) const {
  std::uint64_t state = settings_.seed ^ (stream * 0x9E3779B97F4A7C15ull);
  return analysis::splitmix64(state);
}

FrameAngles SimBench::trueAngles(Nanos t) const {
  return FrameAngles{turntable_->trueAngleDeg(Axis::Outer, t), turntable_->trueAngleDeg(Axis::Inner, t)};
}

StarLight SimBench::starLight(Nanos t) const {
  return starSimulator_->lightAt(t);
}

SimulatedInstrument& SimBench::attachSensor(std::unique_ptr<SimulatedInstrument> sensor) {
  if (!sensor) throw std::invalid_argument("SimBench::attachSensor: no sensor given");
  sensor_ = std::move(sensor);
  return *sensor_;
}

std::vector<NamedInstrument> SimBench::instruments() {
  std::vector<NamedInstrument> list{{"turntable", turntable_.get()},
                                    {"star_simulator", starSimulator_.get()}};
  if (sensor_) list.push_back({"sensor", sensor_.get()});
  return list;
}

}  // namespace sb::devices::sim
