#include "wiring.h"

#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <utility>

#include "acquisition/bench_config_text.h"
#include "acquisition/motion_limits.h"
#include "devices/driver_registry.h"
#include "devices/parport_transport.h"
#include "devices/real_time_pacer.h"
#include "devices/sensor_link_receiver.h"
#include "devices/serial_ports.h"
#include "devices/serial_transport.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/loopback_transport.h"
#include "devices/sim/simulated_sensor.h"
#include "devices/tcp_transport.h"
#include "devices/tracing_transport.h"

namespace sb::app {

namespace sim = devices::sim;
using devices::Nanos;

sim::TurntableSimSettings toTurntableSimSettings(const acq::TurntableConfig& config) {
  sim::TurntableSimSettings s;
  s.outer.limits = config.outer.limits;
  s.inner.limits = config.inner.limits;
  for (auto* axis : {&s.outer, &s.inner}) {
    axis->vibrationArcsecPerDegS2 = config.sim.vibrationArcsecPerDegS2;
    axis->vibrationTau = config.sim.vibrationTau;
    axis->vibrationFrequencyHz = config.sim.vibrationHz;
  }
  if (config.sim.angleErrorEnabled) {
    s.outerErrorMinArcsec = config.sim.outerErrorMinArcsec;
    s.outerErrorMaxArcsec = config.sim.outerErrorMaxArcsec;
    s.innerErrorMinArcsec = config.sim.innerErrorMinArcsec;
    s.innerErrorMaxArcsec = config.sim.innerErrorMaxArcsec;
  } else {
    // The error model rescales its harmonics onto [min, max]; a zero span is a perfect frame.
    s.outerErrorMinArcsec = s.outerErrorMaxArcsec = 0.0;
    s.innerErrorMinArcsec = s.innerErrorMaxArcsec = 0.0;
  }
  return s;
}

sim::StarSimulatorSimSettings toStarSimulatorSimSettings(const acq::StarSimulatorConfig& config) {
  sim::StarSimulatorSimSettings s;
  s.settleTime = config.sim.settle;
  s.settleJitter = config.sim.settleJitter;
  s.magnitudeOffset = config.sim.magnitudeOffset;
  s.fluxStabilitySigma = config.sim.fluxStabilitySigma;
  return s;
}

sim::SimBenchSettings toSimBenchSettings(const acq::BenchConfig& bench) {
  sim::SimBenchSettings s;
  s.seed = bench.seed;
  s.turntable = toTurntableSimSettings(bench.turntable);
  s.starSimulator = toStarSimulatorSimSettings(bench.starSimulator);
  return s;
}

sim::FaultSettings toFaultSettings(const acq::LinkFaults& faults, std::uint64_t seed,
                                   sim::OutputFraming framing, Nanos start) {
  sim::FaultSettings s;
  s.seed = seed;
  s.framing = framing;
  s.delayProbability = faults.delayProbability;
  s.delay = faults.delay;
  s.dropUnitProbability = faults.dropUnitProbability;
  s.linkDropProbability = faults.linkDropProbability;
  s.linkDropDuration = faults.linkDropDuration;
  s.garbleSyncProbability = faults.garbleSyncProbability;
  s.garbleLengthProbability = faults.garbleLengthProbability;
  s.dropByteProbability = faults.dropByteProbability;
  s.garbleByteProbability = faults.garbleByteProbability;
  s.delayUnits.insert(faults.delayUnits.begin(), faults.delayUnits.end());
  s.dropUnits.insert(faults.dropUnits.begin(), faults.dropUnits.end());
  s.dropBytes.insert(faults.dropBytes.begin(), faults.dropBytes.end());
  s.garbleBytes.insert(faults.garbleBytes.begin(), faults.garbleBytes.end());
  for (const auto& drop : faults.linkDrops) s.linkDrops.push_back({start + drop.at, drop.duration});
  return s;
}

sim::SensorFaults toSensorFaults(const acq::SensorFaults& faults, Nanos start) {
  sim::SensorFaults s;
  s.starLostProbability = faults.starLostProbability;
  for (const auto& w : faults.starLostDuring) s.starLostDuring.push_back({start + w.from, start + w.to});
  s.spuriousStarProbability = faults.spuriousStarProbability;
  s.spuriousStar = {faults.spuriousStarDxPx, faults.spuriousStarDyPx, faults.spuriousStarMagnitude};
  s.dropProbability = faults.droppedFrameProbability;
  for (const auto& w : faults.droppedFramesDuring) s.dropDuring.push_back({start + w.from, start + w.to});
  return s;
}

Result<SimulatedBench> makeSimulatedBench(const acq::BenchConfig& bench, bool simulatedTime) {
  SimulatedBench out;
  if (simulatedTime) {
    out.clock = std::make_unique<devices::SimulatedClock>();
  } else {
    out.clock = std::make_unique<devices::SteadyClock>();
  }
  const auto settings = toSimBenchSettings(bench);
  if (auto ok = settings.validate(); !ok) {
    return fail(Errc::Config, "simulated bench '" + bench.name + "': " + ok.error().message);
  }
  out.bench = std::make_unique<sim::SimBench>(settings, *out.clock);
  // The bench file's fault instants count from power-up, which is now on whichever clock.
  const Nanos start = out.clock->now();
  out.start = start;
  for (const auto at : bench.turntable.faults.followingErrorAt) {
    out.bench->turntable().injectFollowingError(bench.turntable.faults.followingErrorAxis, start + at);
  }
  for (const auto at : bench.starSimulator.faults.lampFailureAt) {
    out.bench->starSimulator().scheduleLampFailure(start + at);
  }
  for (const auto at : bench.starSimulator.faults.overTemperatureAt) {
    out.bench->starSimulator().scheduleOverTemperature(start + at);
  }
  const auto params = acq::sensorSimParams(bench, out.bench->instrumentSeed(sim::SimBench::kSensorStream));
  sim::SimulatedSensorOptions options;
  options.testMode = bench.sensor.sim.windowOutput;
  options.windowSidePx = bench.sensor.sim.windowSidePx;
  auto sensor = sim::SimulatedSensor::create(params, options, *out.bench, start);
  if (!sensor) return fail(Errc::Config, "simulated sensor: " + sensor.error().message);
  if (auto ok = (*sensor)->setFaults(toSensorFaults(bench.sensor.faults, start)); !ok) {
    return fail(Errc::Config, "bench '" + bench.name + "': [sensor.faults]: " + ok.error().message);
  }
  out.bench->attachSensor(std::move(*sensor));
  return out;
}

BenchWiring::~BenchWiring() {
  // Drivers first (they may still talk to the served instruments), then the servers, then physics.
  sensor_.reset();
  starSimulator_.reset();
  turntable_.reset();
  replay_.reset();
  server_.reset();
  faulty_ = {};
  simBench_.reset();
}

acq::Instruments BenchWiring::instruments() {
  return acq::Instruments{*turntable_, *starSimulator_, *sensor_, *clock_};
}

Result<BenchSource> loadBenchSource(const std::string& path) {
  BenchSource source;
  if (path.empty()) {
    source.config = acq::defaultBenchConfig();
    source.fileName = kEmbeddedBenchName;
    source.text = storedBenchText(source.config, "");
    return source;
  }
  auto text = acq::readTextFile(path);
  if (!text) return fail(Errc::Config, "bench file " + text.error().message);
  auto config = acq::parseBenchConfig(*text, path);
  if (!config) return tl::unexpected(config.error());
  source.config = std::move(*config);
  source.fileName = path;
  source.text = storedBenchText(source.config, *text);
  return source;
}

std::string benchOrigin(std::string_view benchFileName) {
  if (benchFileName == kEmbeddedBenchName) return "the embedded simulated bench";
  return "bench file " + std::string(benchFileName);
}

std::string storedBenchText(const acq::BenchConfig& config, const std::string& verbatim) {
  std::string text = acq::benchConfigToToml(config);
  if (verbatim.empty()) return text;
  // Far beyond any bench file; keeps the stored text inside the reader's 1 MiB bound.
  constexpr std::size_t kMaxVerbatimBytes = 256 * 1024;
  text += "\n# ---- the bench file as written, kept for the record (not read back) ----\n";
  if (verbatim.size() > kMaxVerbatimBytes) {
    return text + fmt::format("# ({} bytes: too long to keep)\n", verbatim.size());
  }
  std::size_t start = 0;
  while (start < verbatim.size()) {
    std::size_t end = verbatim.find('\n', start);
    if (end == std::string::npos) end = verbatim.size();
    std::string line = verbatim.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // A comment may hold no control character but a tab (the file parsed, so there is none).
    for (char& c : line) {
      if ((static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f) c = '?';
    }
    text += line.empty() ? "#\n" : "# " + line + "\n";
    start = end + 1;
  }
  return text;
}

namespace {
// Stored as "starbench 0.2.0"; older test fixtures store the bare number.
std::string_view versionNumber(std::string_view softwareVersion) {
  const auto space = softwareVersion.rfind(' ');
  return space == std::string_view::npos ? softwareVersion : softwareVersion.substr(space + 1);
}
}  // namespace

Result<acq::BenchConfig> storedBench(const std::string& benchFileName, const std::string& benchText,
                                     std::string_view softwareVersion) {
  // A session recorded before the sensor presets existed ran today's `ideal` sensor.
  const bool beforePresets = acq::predatesSensorPresets(versionNumber(softwareVersion));
  if (legacyBenchNote(benchFileName, benchText)) {
    acq::BenchConfig config = acq::defaultBenchConfig();
    if (beforePresets) config.sensor.sim = acq::sensorSimPreset(devices::sim::SensorPreset::Ideal);
    return config;
  }
  acq::BenchParseOptions options;
  if (beforePresets) options.sensorPresetWhenUnset = devices::sim::SensorPreset::Ideal;
  return acq::parseBenchConfig(benchText, benchFileName + " (as stored)", options);
}

std::optional<std::string> legacyBenchNote(const std::string& benchFileName, const std::string& benchText) {
  if (benchFileName != kEmbeddedBenchName || !benchText.empty()) return std::nullopt;
  return std::string(
             "bench text empty (legacy session): read with the built-in simulated bench of starbench ") +
         STARBENCH_VERSION + " and the sensor of the version that recorded it (preset \"ideal\")";
}

void addDbOption(CLI::App& command, CommonArgs& args) {
  command
      .add_option("--db", args.dbPath,
                  "the session store (SQLite file), or the archive for reading (postgresql://...)")
      ->capture_default_str();
}

void addBenchOption(CLI::App& command, CommonArgs& args) {
  command.add_option("--bench", args.benchPath, "bench file (default: the embedded simulated bench)");
}

int reportError(std::string_view command, const Error& error) {
  fmt::print(stderr, "starbench {}: {}\n", command, error.message);
  const bool usage = error.code == Errc::Config || error.code == Errc::InvalidArgument;
  return usage ? 2 : 1;
}

namespace {

// Random streams of the link-fault wrappers: turntable, star simulator, sensor (after SimBench's).
constexpr std::uint64_t kLinkFaultStream = 16;

struct Endpoint {
  std::unique_ptr<devices::ByteTransport> transport;
  std::string description;
};

Result<Endpoint> hardwareTransport(const std::string& instrument, const acq::LinkConfig& link) {
  switch (link.kind) {
    case acq::LinkKind::Serial: {
      auto lister = devices::makeSystemPortLister();
      auto path = devices::resolvePort(link.serial.path, *lister);
      if (!path) {
        return fail(path.error().code, fmt::format("{}: serial port '{}': {}", instrument, link.serial.path,
                                                   path.error().message));
      }
      devices::SerialSettings s;
      s.device = *path;
      s.baudRate = static_cast<unsigned>(link.serial.baud);
      if (auto ok = s.validate(); !ok) return fail(Errc::Config, instrument + ": " + ok.error().message);
      return Endpoint{std::make_unique<devices::SerialTransport>(s),
                      fmt::format("serial {} @{}", *path, link.serial.baud)};
    }
    case acq::LinkKind::Tcp: {
      devices::TcpSettings s;
      s.host = link.tcp.host;
      s.port = static_cast<std::uint16_t>(link.tcp.port);
      s.connectTimeout = link.connectTimeout;
      if (auto ok = s.validate(); !ok) return fail(Errc::Config, instrument + ": " + ok.error().message);
      return Endpoint{std::make_unique<devices::TcpTransport>(s), fmt::format("tcp {}:{}", s.host, s.port)};
    }
    case acq::LinkKind::Parport: {
      devices::ParportSettings s;
      s.device = link.parportDevice;
      if (auto ok = s.validate(); !ok) return fail(Errc::Config, instrument + ": " + ok.error().message);
      return Endpoint{std::make_unique<devices::ParportTransport>(s), "parport " + link.parportDevice};
    }
    case acq::LinkKind::Sim:
    case acq::LinkKind::Replay:
      break;
  }
  return fail(Errc::Config, instrument + ": not a hardware link");
}

// The served instrument's address the driver connects to: TCP when the bench says tcp, else the pty.
Result<Endpoint> servedTransport(const std::string& instrument, const acq::LinkConfig& link,
                                 const sim::BenchServer& server) {
  for (const auto& served : server.listening()) {
    if (served.instrument != instrument) continue;
    if (link.simTransport == acq::SimTransport::Tcp) {
      const auto colon = served.tcp.rfind(':');
      if (colon == std::string::npos) break;
      devices::TcpSettings s;
      s.host = served.tcp.substr(0, colon);
      s.port = static_cast<std::uint16_t>(std::stoi(served.tcp.substr(colon + 1)));
      s.connectTimeout = link.connectTimeout;
      return Endpoint{std::make_unique<devices::TcpTransport>(s), "served, tcp " + served.tcp};
    }
    devices::SerialSettings s;
    s.device = served.pty;
    s.baudRate = static_cast<unsigned>(link.serial.baud > 0 ? link.serial.baud : 115200);
    return Endpoint{std::make_unique<devices::SerialTransport>(s), "served, pty " + served.pty};
  }
  return fail(Errc::Io, instrument + ": the simulated instrument is not being served");
}

}  // namespace

std::vector<std::pair<std::string, sim::FaultyInstrument*>> LinkFaultWrappers::named() const {
  std::vector<std::pair<std::string, sim::FaultyInstrument*>> out;
  if (turntable) out.emplace_back(kTurntable, turntable.get());
  if (starSimulator) out.emplace_back(kStarSimulator, starSimulator.get());
  if (sensor) out.emplace_back(kSensor, sensor.get());
  return out;
}

namespace {

// One fault stream per instrument, after the bench's own streams, so a seed reproduces the damage.
Result<std::unique_ptr<sim::FaultyInstrument>> linkFaultWrapper(
    const acq::BenchConfig& bench, sim::SimBench& simBench, std::string_view name,
    const acq::LinkFaults& faults, sim::SimulatedInstrument* instrument, std::uint64_t stream, Nanos start) {
  if (!faults.any() || instrument == nullptr) return std::unique_ptr<sim::FaultyInstrument>();
  const auto framing = name == kSensor ? sim::OutputFraming::SensorFrames : sim::OutputFraming::Lines;
  auto settings = toFaultSettings(faults, simBench.instrumentSeed(kLinkFaultStream + stream), framing, start);
  if (auto ok = settings.validate(); !ok) {
    return fail(Errc::Config,
                fmt::format("bench '{}': [{}.faults]: {}", bench.name, name, ok.error().message));
  }
  return std::make_unique<sim::FaultyInstrument>(*instrument, std::move(settings));
}

}  // namespace

Result<LinkFaultWrappers> makeLinkFaultWrappers(const acq::BenchConfig& bench, sim::SimBench& simBench,
                                                Nanos start) {
  LinkFaultWrappers w;
  auto tt = linkFaultWrapper(bench, simBench, kTurntable, bench.turntable.faults.link, &simBench.turntable(),
                             0, start);
  if (!tt) return tl::unexpected(tt.error());
  w.turntable = std::move(*tt);
  auto ss = linkFaultWrapper(bench, simBench, kStarSimulator, bench.starSimulator.faults.link,
                             &simBench.starSimulator(), 1, start);
  if (!ss) return tl::unexpected(ss.error());
  w.starSimulator = std::move(*ss);
  auto sn = linkFaultWrapper(bench, simBench, kSensor, bench.sensor.faults.link, simBench.sensor(), 2, start);
  if (!sn) return tl::unexpected(sn.error());
  w.sensor = std::move(*sn);
  return w;
}

namespace {

// What wireBench knows of one instrument's link, by role.
struct InstrumentLink {
  std::string_view name;  // the bench file's table; the served instrument's name
  const acq::LinkConfig& link;
  const acq::LinkFaults& faults;
  devices::TraceFormat traceFormat;  // the sensor's frames are binary
  bool parportAllowed;
};

struct LinkContext {
  devices::Clock& clock;
  sim::SimulatedInstrument* simulated;  // in this process, or null
  sim::FaultyInstrument* faulty;        // its link-fault wrapper, or null
  const sim::BenchServer* server;
  WireTrace& trace;
};

// The host's end of one instrument's link: in-process loopback, the served instrument, or hardware;
// wrapped in a TracingTransport when the bench file says `trace = true`.
Result<Endpoint> hostEnd(const InstrumentLink& l, const LinkContext& c) {
  Endpoint endpoint;
  if (l.link.kind == acq::LinkKind::Sim && l.link.simTransport == acq::SimTransport::InProcess) {
    sim::SimulatedInstrument* instrument = c.faulty ? c.faulty : c.simulated;
    endpoint.description = c.faulty ? "simulated, in-process, with link faults" : "simulated, in-process";
    auto loopback = std::make_unique<sim::LoopbackTransport>(*instrument, c.clock, std::string(l.name));
    if (c.faulty) c.faulty->attachLink(loopback.get());
    endpoint.transport = std::move(loopback);
  } else if (l.link.kind == acq::LinkKind::Sim) {
    auto e = servedTransport(std::string(l.name), l.link, *c.server);
    if (!e) return tl::unexpected(e.error());
    endpoint = std::move(*e);
    if (c.faulty) endpoint.description += ", with link faults";
  } else {
    if (!l.parportAllowed && l.link.kind == acq::LinkKind::Parport) {
      return fail(Errc::Config, std::string(l.name) + ": a parallel port carries the sensor link only");
    }
    auto e = hardwareTransport(std::string(l.name), l.link);
    if (!e) return tl::unexpected(e.error());
    endpoint = std::move(*e);
  }
  if (l.link.trace) {
    endpoint.transport = std::make_unique<devices::TracingTransport>(
        std::move(endpoint.transport), c.clock, std::string(l.name), l.traceFormat,
        [&trace = c.trace](const std::string& line) { trace.write(line); });
    endpoint.description += ", traced";
  }
  return endpoint;
}

devices::DriverSettings driverSettings(std::chrono::milliseconds replyTimeout,
                                       std::chrono::milliseconds resetTimeout, int retries) {
  devices::DriverSettings s;
  s.replyTimeout = replyTimeout;
  s.resetTimeout = resetTimeout;
  s.retries = retries;
  return s;
}

Error unknownDriver(const acq::BenchConfig& bench, std::string_view table, const std::string& driver,
                    const std::vector<std::string>& known) {
  return Error{Errc::Config, fmt::format("bench '{}': [{}] driver = \"{}\" is not a driver of this build "
                                         "(known: {})",
                                         bench.name, table, driver, devices::quotedList(known))};
}

}  // namespace

namespace {

// Simulated time held to the wall clock: the replay's time line stays exact (and the analysis with
// it) whatever the host's own delays, while a person watches it at `speed` times the recorded pace.
class PacedClock final : public devices::Clock {
 public:
  explicit PacedClock(double speed) : pacer_(simulated_, wall_, speed) { pacer_.pace(); }
  Nanos now() const override { return simulated_.now(); }
  void sleepFor(Nanos duration) override {
    simulated_.sleepFor(duration);
    pacer_.pace();
  }

 private:
  devices::SimulatedClock simulated_;
  devices::SteadyClock wall_;
  devices::RealTimePacer pacer_;
};

std::string limitsOrigin(const acq::BenchConfig& bench, std::string_view benchOrigin) {
  return benchOrigin.empty() ? "bench '" + bench.name + "'" : std::string(benchOrigin);
}

}  // namespace

Result<BenchWiring> wireReplayBench(const acq::BenchConfig& bench, std::string_view benchOrigin,
                                    std::optional<double> speed) {
  if (!bench.replayed()) return fail(Errc::Config, "bench '" + bench.name + "' is not a replayed bench");
  if (speed && !(*speed > 0.0 && std::isfinite(*speed))) {
    return fail(Errc::InvalidArgument, fmt::format("replay speed {} must be a positive number", *speed));
  }
  BenchWiring w;
  w.trace_ = std::make_unique<WireTrace>();
  if (speed) {
    w.clock_ = std::make_unique<PacedClock>(*speed);
  } else {
    w.clock_ = std::make_unique<devices::SimulatedClock>();
  }
  const acq::LinkConfig& link = bench.sensor.link;
  auto replay = acq::ReplayBench::open(link.replayStore, link.replaySession, *w.clock_, bench);
  if (!replay) return tl::unexpected(replay.error());
  w.replay_ = std::move(*replay);
  w.turntable_ = std::make_unique<acq::LimitGuardedTurntable>(w.replay_->takeTurntable(), bench.turntable,
                                                              limitsOrigin(bench, benchOrigin));
  w.starSimulator_ = w.replay_->takeStarSimulator();
  w.sensor_ = w.replay_->takeSensor();
  const std::string from =
      fmt::format("replay of session {} in {}, {}", link.replaySession, link.replayStore,
                  speed ? fmt::format("{}x the recorded timing", *speed) : "simulated time");
  w.description_ = {std::string(kTurntable) + ": " + from, std::string(kStarSimulator) + ": " + from,
                    std::string(kSensor) + ": " + from};
  return w;
}

Result<BenchWiring> wireBench(const acq::BenchConfig& bench, std::string_view benchOrigin) {
  if (bench.replayed()) {
    return wireReplayBench(bench, benchOrigin,
                           bench.clock == acq::ClockKind::Steady ? std::optional<double>(1.0) : std::nullopt);
  }
  const devices::DriverRegistry drivers = devices::standardDrivers();
  const auto* turntableFactory = drivers.turntable(bench.turntable.driver);
  if (!turntableFactory) {
    return tl::unexpected(unknownDriver(bench, kTurntable, bench.turntable.driver, drivers.turntableNames()));
  }
  const auto* starSimulatorFactory = drivers.starSimulator(bench.starSimulator.driver);
  if (!starSimulatorFactory) {
    return tl::unexpected(
        unknownDriver(bench, kStarSimulator, bench.starSimulator.driver, drivers.starSimulatorNames()));
  }

  const InstrumentLink turntable{kTurntable, bench.turntable.link, bench.turntable.faults.link,
                                 devices::TraceFormat::Text, false};
  const InstrumentLink starSimulator{kStarSimulator, bench.starSimulator.link,
                                     bench.starSimulator.faults.link, devices::TraceFormat::Text, false};
  const InstrumentLink sensor{kSensor, bench.sensor.link, bench.sensor.faults.link, devices::TraceFormat::Hex,
                              true};
  const InstrumentLink* all[] = {&turntable, &starSimulator, &sensor};
  bool anySim = false;
  bool anyServed = false;
  for (const auto* l : all) {
    if (l->faults.any() && l->link.kind != acq::LinkKind::Sim) {
      return fail(Errc::Config, fmt::format("bench '{}': [{}.faults] link faults need a simulated {}",
                                            bench.name, l->name, l->name));
    }
    if (l->link.kind == acq::LinkKind::Sim) {
      anySim = true;
      if (l->link.simTransport != acq::SimTransport::InProcess) anyServed = true;
    }
  }
  const bool simulatedTime = bench.clock == acq::ClockKind::Simulated;
  if (simulatedTime && !bench.allInProcess()) {
    return fail(Errc::Config, "bench '" + bench.name + "': simulated time needs every instrument in-process");
  }

  BenchWiring w;
  w.trace_ = std::make_unique<WireTrace>();
  if (anySim) {
    auto simBench = makeSimulatedBench(bench, simulatedTime);
    if (!simBench) return tl::unexpected(simBench.error());
    w.clock_ = std::move(simBench->clock);
    w.simBench_ = std::move(simBench->bench);
    auto wrappers = makeLinkFaultWrappers(bench, *w.simBench_, simBench->start);
    if (!wrappers) return tl::unexpected(wrappers.error());
    w.faulty_ = std::move(*wrappers);
  } else {
    w.clock_ = std::make_unique<devices::SteadyClock>();
  }
  if (anyServed) {
    sim::BenchServeOptions options;
    options.tcp = true;
    options.pty = true;
    options.basePort = 0;  // ephemeral unless the bench file names a port
    // The bench file's `port` (transport = "tcp") and `pty_link` (transport = "pty") of each served
    // instrument: a strict file format ignores no key.
    for (const InstrumentLink* l : {&turntable, &starSimulator, &sensor}) {
      if (l->link.kind != acq::LinkKind::Sim) continue;
      sim::InstrumentEndpoints endpoint;
      endpoint.instrument = std::string(l->name);
      if (l->link.simTransport == acq::SimTransport::Tcp)
        endpoint.port = static_cast<std::uint16_t>(l->link.tcp.port);
      if (l->link.simTransport == acq::SimTransport::Pty) endpoint.ptyLink = l->link.ptyLink;
      options.endpoints.push_back(std::move(endpoint));
    }
    for (auto& [name, faulty] : w.faulty_.named()) {
      const InstrumentLink* l = name == kTurntable       ? &turntable
                                : name == kStarSimulator ? &starSimulator
                                                         : &sensor;
      if (l->link.simTransport != acq::SimTransport::InProcess) options.wrapped.emplace_back(name, faulty);
    }
    auto server = sim::BenchServer::start(*w.simBench_, options);
    if (!server) return fail(Errc::Io, "serving the simulated instruments: " + server.error().message);
    w.server_ = std::move(*server);
  }

  const auto context = [&w](sim::SimulatedInstrument* simulated, sim::FaultyInstrument* faulty) {
    return LinkContext{*w.clock_, simulated, faulty, w.server_.get(), *w.trace_};
  };
  sim::SimBench* simBench = w.simBench_.get();
  auto turntableEnd =
      hostEnd(turntable, context(simBench ? &simBench->turntable() : nullptr, w.faulty_.turntable.get()));
  if (!turntableEnd) return tl::unexpected(turntableEnd.error());
  auto starSimulatorEnd = hostEnd(
      starSimulator, context(simBench ? &simBench->starSimulator() : nullptr, w.faulty_.starSimulator.get()));
  if (!starSimulatorEnd) return tl::unexpected(starSimulatorEnd.error());
  auto sensorEnd = hostEnd(sensor, context(simBench ? simBench->sensor() : nullptr, w.faulty_.sensor.get()));
  if (!sensorEnd) return tl::unexpected(sensorEnd.error());
  w.description_ = {std::string(kTurntable) + ": " + turntableEnd->description,
                    std::string(kStarSimulator) + ": " + starSimulatorEnd->description,
                    std::string(kSensor) + ": " + sensorEnd->description};

  // Every path that moves the turntable goes through the bench file's limits first.
  const auto& tt = bench.turntable;
  w.turntable_ = std::make_unique<acq::LimitGuardedTurntable>(
      (*turntableFactory)(std::move(turntableEnd->transport), *w.clock_,
                          driverSettings(tt.replyTimeout, tt.resetTimeout, tt.retries)),
      tt, benchOrigin.empty() ? "bench '" + bench.name + "'" : std::string(benchOrigin));
  const auto& ss = bench.starSimulator;
  // The star simulator's *RST shares its reply timeout (ICD).
  w.starSimulator_ = (*starSimulatorFactory)(std::move(starSimulatorEnd->transport), *w.clock_,
                                             driverSettings(ss.replyTimeout, ss.replyTimeout, ss.retries));

  devices::SensorLinkReceiverOptions rx;
  w.sensor_ = std::make_unique<devices::SensorLinkReceiver>(std::move(sensorEnd->transport), *w.clock_, rx);
  return w;
}

}  // namespace sb::app
