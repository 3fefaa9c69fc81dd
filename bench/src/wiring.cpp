#include "wiring.h"

#include <fmt/core.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <utility>

#include "acquisition/bench_config_text.h"
#include "acquisition/motion_limits.h"
#include "devices/parport_transport.h"
#include "devices/serial_ports.h"
#include "devices/serial_transport.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/loopback_transport.h"
#include "devices/sim/simulated_sensor.h"
#include "devices/tcp_transport.h"

#if __has_include("devices/turntable_driver.h") && __has_include(                            \
                                                       "devices/star_simulator_driver.h") && \
                                                       __has_include("devices/sensor_link_receiver.h")
#define STARBENCH_HAVE_DRIVERS 1
#include "devices/sensor_link_receiver.h"
#include "devices/star_simulator_driver.h"
#include "devices/turntable_driver.h"
#else
#define STARBENCH_HAVE_DRIVERS 0
#endif

namespace sb::app {

namespace sim = devices::sim;
using devices::Nanos;

sim::TurntableSimSettings toTurntableSimSettings(const acq::TurntableConfig& config) {
  sim::TurntableSimSettings s;
  s.outer.limits = config.outer.limits;
  s.inner.limits = config.inner.limits;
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

sim::SensorSimParams toSensorSimParams(const acq::BenchConfig& bench, std::uint64_t seed) {
  const acq::SensorSim& c = bench.sensor.sim;
  sim::SensorSimParams p;
  p.optics = c.optics;
  p.axisSigns = acq::imageAxisSigns(bench);
  p.pixel = c.pixel;
  p.map = c.map;
  p.field = c.field;
  p.onBoard.designMagnitude = c.designMagnitude;
  p.photometry.sensorBandLoNm = c.photometry.bandLoNm;
  p.photometry.sensorBandHiNm = c.photometry.bandHiNm;
  p.photometry.qeAtLo = c.photometry.qeAtLo;
  p.photometry.qeAtHi = c.photometry.qeAtHi;
  p.photometry.zeroPointScale = c.photometry.zeroPointScale;
  p.photometry.analogGain = c.photometry.analogGain;
  p.photometry.fullWellE = c.photometry.fullWellE;
  p.photometry.adcBits = c.photometry.adcBits;
  p.noise.shotNoise = c.noise.shotNoise;
  p.noise.backgroundMeanGrey = c.noise.backgroundMeanGrey;
  p.noise.backgroundStdGrey = c.noise.backgroundStdGrey;
  p.noise.readNoiseE = c.noise.readNoiseE;
  p.onBoard.thresholdGrey = c.onBoard.thresholdGrey;
  p.onBoard.centroidWindowPx = c.onBoard.centroidWindowPx;
  p.onBoard.blendDistancePx = c.onBoard.blendDistancePx;
  p.timing.frameRateHz = bench.sensor.frameRateHz;
  p.timing.exposure = bench.sensor.exposure;
  p.timing.clockDriftPpm = c.clockDriftPpm;
  p.seed = seed;
  return p;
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
  const auto params = toSensorSimParams(bench, out.bench->instrumentSeed(sim::SimBench::kSensorStream));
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
  server_.reset();
  for (auto& faulty : faulty_) faulty.reset();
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
  command.add_option("--db", args.dbPath, "the session store (SQLite file)")->capture_default_str();
}

void addBenchOption(CLI::App& command, CommonArgs& args) {
  command.add_option("--bench", args.benchPath, "bench file (default: the embedded simulated bench)");
}

int reportError(std::string_view command, const Error& error) {
  fmt::print(stderr, "starbench {}: {}\n", command, error.message);
  const bool usage = error.code == Errc::Config || error.code == Errc::InvalidArgument;
  return usage ? 2 : 1;
}

bool driversAvailable() {
  return STARBENCH_HAVE_DRIVERS != 0;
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

Result<LinkFaultWrappers> makeLinkFaultWrappers(const acq::BenchConfig& bench, sim::SimBench& simBench,
                                                Nanos start) {
  const acq::LinkFaults* tables[3] = {&bench.turntable.faults.link, &bench.starSimulator.faults.link,
                                      &bench.sensor.faults.link};
  sim::SimulatedInstrument* instruments[3] = {&simBench.turntable(), &simBench.starSimulator(),
                                              simBench.sensor()};
  const char* names[3] = {"turntable", "star_simulator", "sensor"};
  LinkFaultWrappers wrappers;
  for (std::size_t i = 0; i < 3; ++i) {
    if (!tables[i]->any() || instruments[i] == nullptr) continue;
    // One fault stream per instrument, after the bench's own streams, so a seed reproduces the damage.
    const auto framing = i == 2 ? sim::OutputFraming::SensorFrames : sim::OutputFraming::Lines;
    const auto seed = simBench.instrumentSeed(kLinkFaultStream + i);
    auto settings = toFaultSettings(*tables[i], seed, framing, start);
    if (auto ok = settings.validate(); !ok) {
      return fail(Errc::Config,
                  fmt::format("bench '{}': [{}.faults]: {}", bench.name, names[i], ok.error().message));
    }
    wrappers[i] = std::make_unique<sim::FaultyInstrument>(*instruments[i], std::move(settings));
  }
  return wrappers;
}

void logToStderr() {
  // The drivers log through spdlog's default logger, which writes to stdout; stdout belongs to
  // the commands' output (the last line of `run` is `session N`, JSON lines must stay JSON).
  static const bool done = [] {
    spdlog::set_default_logger(spdlog::stderr_color_mt("starbench"));
    return true;
  }();
  (void)done;
}

Result<BenchWiring> wireBench(const acq::BenchConfig& bench, std::string_view benchOrigin) {
  logToStderr();
#if !STARBENCH_HAVE_DRIVERS
  (void)bench;
  (void)benchOrigin;
  return fail(Errc::Config, "this build of starbench has no host drivers (devices/*_driver.h)");
#else
  BenchWiring w;
  const acq::LinkConfig* links[3] = {&bench.turntable.link, &bench.starSimulator.link, &bench.sensor.link};
  const char* names[3] = {"turntable", "star_simulator", "sensor"};
  bool anySim = false;
  bool anyServed = false;
  for (const auto* link : links) {
    if (link->kind == acq::LinkKind::Sim) {
      anySim = true;
      if (link->simTransport != acq::SimTransport::InProcess) anyServed = true;
    }
  }
  const acq::LinkFaults* linkFaults[3] = {&bench.turntable.faults.link, &bench.starSimulator.faults.link,
                                          &bench.sensor.faults.link};
  const bool simulatedTime = bench.clock == acq::ClockKind::Simulated;
  for (int i = 0; i < 3; ++i) {
    if (linkFaults[i]->any() && links[i]->kind != acq::LinkKind::Sim) {
      return fail(Errc::Config, fmt::format("bench '{}': [{}.faults] link faults need a simulated {}",
                                            bench.name, names[i], names[i]));
    }
  }
  Nanos start{0};
  if (simulatedTime && !bench.allInProcess()) {
    return fail(Errc::Config, "bench '" + bench.name + "': simulated time needs every instrument in-process");
  }
  if (anySim) {
    auto simBench = makeSimulatedBench(bench, simulatedTime);
    if (!simBench) return tl::unexpected(simBench.error());
    w.clock_ = std::move(simBench->clock);
    w.simBench_ = std::move(simBench->bench);
    start = simBench->start;
    auto wrappers = makeLinkFaultWrappers(bench, *w.simBench_, start);
    if (!wrappers) return tl::unexpected(wrappers.error());
    w.faulty_ = std::move(*wrappers);
  } else {
    w.clock_ = std::make_unique<devices::SteadyClock>();
  }
  if (anyServed) {
    sim::BenchServeOptions options;
    options.tcp = true;
    options.pty = true;
    options.basePort = 0;  // ephemeral: a served bench inside the program needs no fixed port
    for (int i = 0; i < 3; ++i) {
      if (w.faulty_[i] && links[i]->simTransport != acq::SimTransport::InProcess) {
        options.wrapped.emplace_back(names[i], w.faulty_[i].get());
      }
    }
    auto server = sim::BenchServer::start(*w.simBench_, options);
    if (!server) return fail(Errc::Io, "serving the simulated instruments: " + server.error().message);
    w.server_ = std::move(*server);
  }

  std::unique_ptr<devices::ByteTransport> transports[3];
  for (int i = 0; i < 3; ++i) {
    const auto& link = *links[i];
    Endpoint endpoint;
    if (link.kind == acq::LinkKind::Sim && link.simTransport == acq::SimTransport::InProcess) {
      sim::SimulatedInstrument* instrument = nullptr;
      if (i == 0) instrument = &w.simBench_->turntable();
      if (i == 1) instrument = &w.simBench_->starSimulator();
      if (i == 2) instrument = w.simBench_->sensor();
      endpoint.description = "simulated, in-process";
      if (w.faulty_[i]) {
        instrument = w.faulty_[i].get();
        endpoint.description += ", with link faults";
      }
      auto loopback = std::make_unique<sim::LoopbackTransport>(*instrument, *w.clock_, names[i]);
      if (w.faulty_[i]) w.faulty_[i]->attachLink(loopback.get());
      endpoint.transport = std::move(loopback);
    } else if (link.kind == acq::LinkKind::Sim) {
      auto e = servedTransport(names[i], link, *w.server_);
      if (!e) return tl::unexpected(e.error());
      endpoint = std::move(*e);
      if (w.faulty_[i]) endpoint.description += ", with link faults";
    } else {
      if (i != 2 && link.kind == acq::LinkKind::Parport) {
        return fail(Errc::Config, std::string(names[i]) + ": a parallel port carries the sensor link only");
      }
      auto e = hardwareTransport(names[i], link);
      if (!e) return tl::unexpected(e.error());
      endpoint = std::move(*e);
    }
    w.description_.push_back(std::string(names[i]) + ": " + endpoint.description);
    transports[i] = std::move(endpoint.transport);
  }

  devices::TurntableDriverOptions tt;
  tt.replyTimeout = bench.turntable.replyTimeout;
  tt.resetTimeout = bench.turntable.resetTimeout;
  tt.queryRetries = bench.turntable.retries;
  // Every path that moves the turntable goes through the bench file's limits first.
  w.turntable_ = std::make_unique<acq::LimitGuardedTurntable>(
      std::make_unique<devices::TurntableDriver>(std::move(transports[0]), *w.clock_, tt), bench.turntable,
      benchOrigin.empty() ? "bench '" + bench.name + "'" : std::string(benchOrigin));

  devices::StarSimulatorDriverOptions ss;
  ss.replyTimeout = bench.starSimulator.replyTimeout;
  ss.queryRetries = bench.starSimulator.retries;
  w.starSimulator_ = std::make_unique<devices::StarSimulatorDriver>(std::move(transports[1]), *w.clock_, ss);

  devices::SensorLinkReceiverOptions rx;
  w.sensor_ = std::make_unique<devices::SensorLinkReceiver>(std::move(transports[2]), *w.clock_, rx);
  return w;
#endif
}

}  // namespace sb::app
