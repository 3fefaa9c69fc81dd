#pragma once
// From a parsed bench file to concrete instruments. The program owns what is built here for as
// long as the runner (or a command) borrows it through instruments(); configuration alone decides
// whether a driver talks to a simulated instrument in this process, to one served on a pty / TCP
// port, or to hardware. Nothing else in the program asks which.

#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "acquisition/bench_config.h"
#include "acquisition/instruments.h"
#include "acquisition/replay_bench.h"
#include "analysis/optics.h"
#include "analysis/result.h"
#include "devices/clock.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/instrument_server.h"
#include "devices/sim/sensor_model.h"
#include "devices/sim/sim_bench.h"
#include "devices/sim/simulated_sensor.h"
#include "devices/sim/star_simulator_sim.h"
#include "devices/sim/turntable_sim.h"
#include "devices/star_sensor_link.h"
#include "devices/star_simulator.h"
#include "devices/transport.h"
#include "devices/turntable.h"
#include "wire_trace.h"

namespace sb::app {

// The instruments' names: the bench file's tables, the served instruments, the messages.
inline constexpr std::string_view kTurntable = "turntable";
inline constexpr std::string_view kStarSimulator = "star_simulator";
inline constexpr std::string_view kSensor = "sensor";

// The config's plain simulation structs mapped onto the simulated instruments' parameter structs.
devices::sim::TurntableSimSettings toTurntableSimSettings(const acq::TurntableConfig& config);
devices::sim::StarSimulatorSimSettings toStarSimulatorSimSettings(const acq::StarSimulatorConfig& config);
devices::sim::SimBenchSettings toSimBenchSettings(const acq::BenchConfig& bench);
// The simulated sensor's: acq::sensorSimParams (acquisition/bench_config.h).
// The bench file's fault tables; its millisecond instants count from `start` on the bench clock.
devices::sim::FaultSettings toFaultSettings(const acq::LinkFaults& faults, std::uint64_t seed,
                                            devices::sim::OutputFraming framing, devices::Nanos start);
devices::sim::SensorFaults toSensorFaults(const acq::SensorFaults& faults, devices::Nanos start);
// The geometry the analysis uses for the optics truth method (acquisition/bench_config.h).
using acq::benchGeometry;

// A simulated bench (physics, no links), on the given clock; the sensor is attached.
struct SimulatedBench {
  std::unique_ptr<devices::Clock> clock;  // SimulatedClock in-process, SteadyClock when served
  std::unique_ptr<devices::sim::SimBench> bench;
  devices::Nanos start{0};  // power-up on `clock`: the instant the bench file's fault times count from
};
// Io / InvalidArgument when the parameters do not validate (named). Applies the instrument-level
// faults of the bench file (following error, lamp, over temperature, sensor faults).
Result<SimulatedBench> makeSimulatedBench(const acq::BenchConfig& bench, bool simulatedTime);

// The bench file's link-fault tables ([turntable.faults] ... link keys) as wrappers around the
// simulated instruments of `simBench` (turntable, star simulator, sensor; null where the table
// asks for none), each with its own random stream of the bench's seed. Config naming the table
// when one does not validate. In-process, a wrapper's link drops act on its loopback; served, on
// the instrument's endpoints (BenchServeOptions::wrapped).
struct LinkFaultWrappers {
  std::unique_ptr<devices::sim::FaultyInstrument> turntable;
  std::unique_ptr<devices::sim::FaultyInstrument> starSimulator;
  std::unique_ptr<devices::sim::FaultyInstrument> sensor;
  // The wrappers there are, by instrument name, as BenchServeOptions::wrapped takes them.
  std::vector<std::pair<std::string, devices::sim::FaultyInstrument*>> named() const;
};
Result<LinkFaultWrappers> makeLinkFaultWrappers(const acq::BenchConfig& bench,
                                                devices::sim::SimBench& simBench, devices::Nanos start);

// Everything a command borrows, owned in one place; members are destroyed in reverse order, so
// the drivers go before the transports' servers and the physics they serve.
class BenchWiring {
 public:
  BenchWiring() = default;
  BenchWiring(BenchWiring&&) = default;
  BenchWiring& operator=(BenchWiring&&) = default;
  ~BenchWiring();

  acq::Instruments instruments();
  devices::Clock& clock() { return *clock_; }
  // One line per instrument: "turntable: tcp 127.0.0.1:40123" (for messages and the log).
  const std::vector<std::string>& description() const { return description_; }

 private:
  friend Result<BenchWiring> wireBench(const acq::BenchConfig& bench, std::string_view benchOrigin);
  friend Result<BenchWiring> wireReplayBench(const acq::BenchConfig& bench, std::string_view benchOrigin,
                                             std::optional<double> speed);

  std::unique_ptr<WireTrace> trace_;  // the traced links' lines go through it; outlives the drivers
  std::unique_ptr<devices::Clock> clock_;
  std::unique_ptr<devices::sim::SimBench> simBench_;
  std::unique_ptr<devices::sim::BenchServer> server_;
  // Link-fault wrappers of the simulated instruments (turntable, star simulator, sensor), or null;
  // they borrow simBench_'s instruments, the loopbacks or the servers borrow them.
  LinkFaultWrappers faulty_;
  std::unique_ptr<acq::ReplayBench> replay_;  // a replayed bench's record; its instruments borrow it
  std::unique_ptr<devices::Turntable> turntable_;
  std::unique_ptr<devices::StarSimulator> starSimulator_;
  std::unique_ptr<devices::StarSensorLink> sensor_;
  std::vector<std::string> description_;
};

// Builds the whole bench: simulated instruments in-process or served here, transports, drivers
// (by the bench file's `driver` names, from devices::standardDrivers()), and a wire trace of each
// link the bench file traces (wire_trace.h). Nothing is opened yet (the runner or the command connects).
// Errors: Config (a device this bench cannot have, a driver name this build does not know), NotFound (a
// usb-serial adapter that is not plugged in), Io (a server that could not listen), each naming the instrument
// and the device file or host. The turntable handed out is always an acq::LimitGuardedTurntable on the
// bench's software limits; `benchOrigin` names them in its refusals ("bench file B"; empty: "bench
// '<name>'").
Result<BenchWiring> wireBench(const acq::BenchConfig& bench, std::string_view benchOrigin = {});

// A replayed bench (every instrument kind = "replay", acquisition/replay_bench.h) on a simulated
// time line: as fast as it goes (`speed` nullopt) or held to the wall clock at `speed` times the
// recorded timing. wireBench() wires one too: at speed 1 for [bench] clock = "steady", else as fast
// as it goes.
Result<BenchWiring> wireReplayBench(const acq::BenchConfig& bench, std::string_view benchOrigin,
                                    std::optional<double> speed);

// The bench a command runs on, and the text the store keeps of it.
inline constexpr const char* kEmbeddedBenchName = "(embedded simulated bench)";
struct BenchSource {
  acq::BenchConfig config;
  std::string fileName;  // as given, or kEmbeddedBenchName
  std::string text;      // what the session stores: storedBenchText() of config and the file
};
// Empty path: defaultBenchConfig(). Errors are Errc::Config / NotFound naming the file and line.
Result<BenchSource> loadBenchSource(const std::string& path);
// Where a bench's limits come from, for messages: "bench file B" or "the embedded simulated bench".
std::string benchOrigin(std::string_view benchFileName);
// The text a session stores of its bench (sessions.bench_text, hashed as bench_sha256): the
// effective configuration written out in full (acq::benchConfigToToml), which is what resume and
// analyse read back, so a later change of defaults changes no stored session; then, for a bench
// file, the file as the user wrote it, commented out line by line (kept for the record, not read).
std::string storedBenchText(const acq::BenchConfig& config, const std::string& verbatim);
// The bench a stored session ran on: its stored text, or, for a legacy session on the embedded
// bench that stored none, this version's embedded bench (see legacyBenchNote).
// A session recorded before sensor presets (software < 0.2.0) is read with the `ideal` preset.
Result<acq::BenchConfig> storedBench(const std::string& benchFileName, const std::string& benchText,
                                     std::string_view softwareVersion);
// For a legacy session stored with an empty bench text, the sentence that says what it is read with.
std::optional<std::string> legacyBenchNote(const std::string& benchFileName, const std::string& benchText);

// Options every command takes.
struct CommonArgs {
  std::string dbPath = "starbench.sqlite";
  std::string benchPath;  // empty: the embedded simulated bench
};
void addDbOption(CLI::App& command, CommonArgs& args);
void addBenchOption(CLI::App& command, CommonArgs& args);

// Prints "starbench <command>: <message>" on stderr and returns the exit code for the error:
// configuration and usage errors 2, everything else (a run that could not be made) 1.
int reportError(std::string_view command, const Error& error);

}  // namespace sb::app
