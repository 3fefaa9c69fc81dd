#pragma once
// The bench file: which instruments the bench has, how each is reached, and, for simulated ones,
// their physical parameters. Plain structs only: the simulated instruments and the drivers are
// built from these by the program's wiring; nothing here opens a port.
//
// Without a bench file the program uses defaultBenchConfig(): the simulated bench in-process on
// simulated time, with the paper's Table 1 parameters. configs/benches/sim.toml spells out the same
// values (a test keeps the two equal). Every key, unit, default and range: docs/configuration.md.

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/enum_names.h"
#include "analysis/optics.h"
#include "analysis/pixel_model.h"
#include "analysis/result.h"
#include "devices/driver_registry.h"
#include "devices/sensor_frames.h"
#include "devices/sensor_sim_params.h"
#include "devices/star_simulator_icd.h"
#include "devices/turntable.h"
#include "devices/turntable_icd.h"

namespace sb::acq {

// How an instrument is reached.
enum class LinkKind {
  Sim,      // simulated instrument (physics below), reached in-process or served (SimTransport)
  Serial,   // RS-232 / RS-422 device file or a USB serial adapter by serial number
  Tcp,      // raw TCP byte stream
  Parport,  // IEEE 1284 EPP through ppdev (sensor only)
  Replay,   // answers from a stored session (acquisition/replay_bench.h); all three instruments or none
};

// Where a simulated instrument runs. In-process is for speed; served instruments are reached
// through the real driver and transport over 127.0.0.1 or a pseudo-terminal.
enum class SimTransport { InProcess, Tcp, Pty };

// The bench's time line: simulated time only works when every instrument is in-process.
enum class ClockKind { Simulated, Steady };

// The bench file's names of these, in the order its errors list them.
inline constexpr auto kLinkKindNames = std::to_array<EnumName<LinkKind>>({{LinkKind::Sim, "sim"},
                                                                          {LinkKind::Serial, "serial"},
                                                                          {LinkKind::Tcp, "tcp"},
                                                                          {LinkKind::Parport, "parport"},
                                                                          {LinkKind::Replay, "replay"}});
static_assert(listsEveryEnumerator(kLinkKindNames));
inline constexpr auto kSimTransportNames = std::to_array<EnumName<SimTransport>>(
    {{SimTransport::InProcess, "inprocess"}, {SimTransport::Tcp, "tcp"}, {SimTransport::Pty, "pty"}});
static_assert(listsEveryEnumerator(kSimTransportNames));
inline constexpr auto kClockKindNames =
    std::to_array<EnumName<ClockKind>>({{ClockKind::Simulated, "simulated"}, {ClockKind::Steady, "steady"}});
static_assert(listsEveryEnumerator(kClockKindNames));

std::string_view toString(LinkKind kind);
std::string_view toString(SimTransport transport);
std::string_view toString(ClockKind clock);

struct SerialLinkConfig {
  // A device file ("/dev/ttyUSB0") or "usb-serial:<SERIAL>" (the adapter's USB serial number,
  // resolved through libserialport at connect time, so the bench survives re-enumeration).
  std::string path;
  int baud =
      0;  // defaults by instrument, from its ICD (turntable_icd.h, star_simulator_icd.h, sensor_frames.h)
  friend bool operator==(const SerialLinkConfig&, const SerialLinkConfig&) = default;
};

struct TcpLinkConfig {
  std::string host = "127.0.0.1";
  int port = 0;  // defaults by instrument, from its ICD (as baud)
  friend bool operator==(const TcpLinkConfig&, const TcpLinkConfig&) = default;
};

struct LinkConfig {
  LinkKind kind = LinkKind::Sim;
  SimTransport simTransport = SimTransport::InProcess;  // kind == Sim only
  SerialLinkConfig serial;                              // kind == Serial
  TcpLinkConfig tcp;  // kind == Tcp, and kind == Sim served over TCP (the listening port)
  std::string parportDevice = "/dev/parport0";  // kind == Parport
  std::string ptyLink;      // kind == Sim served on a pty: optional symlink to the pty's slave, "" none
  std::string replayStore;  // kind == Replay: the session store holding the recorded session
  std::int64_t replaySession = 0;  // kind == Replay: its session number

  std::chrono::milliseconds connectTimeout{2000};
  // Every byte both ways into the log (the session log during a run): devices/tracing_transport.h.
  bool trace = false;
  friend bool operator==(const LinkConfig&, const LinkConfig&) = default;
};

// The ICD's defaults for an instrument's link (serial baud, TCP port).
inline LinkConfig makeLinkConfig(int baud, int tcpPort) {
  LinkConfig link;
  link.serial.baud = baud;
  link.tcp.port = tcpPort;
  return link;
}

// Wire-level fault injection on one instrument's output (devices/sim/fault_injection.h works on
// the same terms). A "unit" is a reply line of an ASCII instrument or a frame of the sensor stream;
// counts are 1-based since power-up, instants are on the instrument's time line since start.
// A garbled byte in a sensor frame is what the host sees as a CRC error.
struct TimedLinkDrop {
  std::chrono::milliseconds at{0};
  std::chrono::milliseconds duration{0};
  friend bool operator==(const TimedLinkDrop&, const TimedLinkDrop&) = default;
};

struct LinkFaults {
  // Per unit.
  double delayProbability = 0.0;
  std::chrono::milliseconds delay{150};  // beyond both ASCII ICDs' reply limits (50 / 100 ms)
  double dropUnitProbability = 0.0;      // a reply never sent (host timeout) / a frame lost
  double linkDropProbability = 0.0;      // a link drop starts instead of sending the unit
  std::chrono::milliseconds linkDropDuration{500};
  double garbleSyncProbability = 0.0;    // sensor only: a sync byte altered
  double garbleLengthProbability = 0.0;  // sensor only: the length field altered
  // Per byte.
  double dropByteProbability = 0.0;
  double garbleByteProbability = 0.0;
  // At given counts and instants.
  std::vector<std::uint64_t> delayUnits;
  std::vector<std::uint64_t> dropUnits;
  std::vector<std::uint64_t> dropBytes;
  std::vector<std::uint64_t> garbleBytes;
  std::vector<TimedLinkDrop> linkDrops;
  bool any() const;
  friend bool operator==(const LinkFaults&, const LinkFaults&) = default;
};

struct TurntableFaults {
  LinkFaults link;
  // Following-error faults (status bit 3, the axis brakes) at these instants.
  devices::Axis followingErrorAxis = devices::Axis::Outer;
  std::vector<std::chrono::milliseconds> followingErrorAt;
  bool any() const;
  friend bool operator==(const TurntableFaults&, const TurntableFaults&) = default;
};

struct StarSimulatorFaults {
  LinkFaults link;
  std::vector<std::chrono::milliseconds> lampFailureAt;      // 301 from then on, until *RST
  std::vector<std::chrono::milliseconds> overTemperatureAt;  // 302, lamp off
  bool any() const;
  friend bool operator==(const StarSimulatorFaults&, const StarSimulatorFaults&) = default;
};

// Half-open [from, to) on the sensor's host time line.
struct TimeWindow {
  std::chrono::milliseconds from{0};
  std::chrono::milliseconds to{0};
  friend bool operator==(const TimeWindow&, const TimeWindow&) = default;
};

struct SensorFaults {
  LinkFaults link;
  // Per exposure.
  double starLostProbability = 0.0;  // an empty star list
  std::vector<TimeWindow> starLostDuring;
  double spuriousStarProbability = 0.0;  // a second star in the image
  double spuriousStarDxPx = 12.0;        // its offset from the real star (|.| <= 24 px)
  double spuriousStarDyPx = -7.0;
  double spuriousStarMagnitude = 5.0;
  double droppedFrameProbability = 0.0;  // dropped on board: the frame counter jumps
  std::vector<TimeWindow> droppedFramesDuring;
  bool any() const;
  friend bool operator==(const SensorFaults&, const SensorFaults&) = default;
};

// One axis of the turntable.
struct AxisConfig {
  // +1 / -1: how this axis' positive rotation maps onto the sensor's image axis (outer -> x,
  // inner -> y). A real bench may be mounted mirrored; the simulated one is +1.
  int sign = +1;
  devices::AxisLimits limits;  // software limits (the controller's; ICD defaults)
  devices::MotionProfile profile;
  // By hand: the devices' AxisLimits and MotionProfile have no operator==.
  friend bool operator==(const AxisConfig& a, const AxisConfig& b) {
    return a.sign == b.sign && a.limits.minDeg == b.limits.minDeg && a.limits.maxDeg == b.limits.maxDeg &&
           a.profile.rateDegPerS == b.profile.rateDegPerS &&
           a.profile.accelDegPerS2 == b.profile.accelDegPerS2 && a.profile.windowDeg == b.profile.windowDeg &&
           a.profile.dwell == b.profile.dwell;
  }
};

struct TurntableSim {
  // The ICD's repeatable, angle-dependent accuracy (peak-peak, arcsec) applied to the true angle.
  bool angleErrorEnabled = true;
  double outerErrorMinArcsec = -0.37;
  double outerErrorMaxArcsec = 0.08;
  double innerErrorMinArcsec = -0.45;
  double innerErrorMaxArcsec = 0.34;
  // The payload's ringing after each move, unseen by the encoder (devices/sim/turntable_sim.h,
  // AxisServoSettings): amplitude per unit of the move's acceleration (0: off), decay time, frequency.
  double vibrationArcsecPerDegS2 = 0.0;
  std::chrono::milliseconds vibrationTau{200};
  double vibrationHz = 3.0;
  friend bool operator==(const TurntableSim&, const TurntableSim&) = default;
};

struct TurntableConfig {
  // The controller's dialect: a name in devices::standardDrivers() (devices/driver_registry.h).
  std::string driver{devices::kIcdAsciiDriver};
  LinkConfig link = makeLinkConfig(devices::turntable_icd::kSerialBaud, devices::turntable_icd::kTcpPort);
  AxisConfig outer{+1, {-180.0, 180.0}, {}};
  AxisConfig inner{+1, {-90.0, 90.0}, {}};
  std::chrono::milliseconds replyTimeout{100};   // ICD: reply within 50 ms
  std::chrono::milliseconds resetTimeout{2500};  // ICD: *RST within 2 s
  int retries = 2;                               // resynchronise-and-resend attempts after a reply timeout
  TurntableSim sim;
  TurntableFaults faults;

  const AxisConfig& axis(devices::Axis which) const { return which == devices::Axis::Outer ? outer : inner; }
  friend bool operator==(const TurntableConfig&, const TurntableConfig&) = default;
};

struct StarSimulatorSim {
  // After LAMP ON or a change of MAG / BAND: settle plus a uniform extra in [0, settleJitter),
  // never more than the ICD's 5.0 s.
  std::chrono::milliseconds settle{2000};
  std::chrono::milliseconds settleJitter{0};
  double magnitudeOffset = 0.0;     // fixed calibration offset (ICD accuracy +-0.05 mv)
  double fluxStabilitySigma = 0.0;  // 1-sigma relative flux drift over an hour (ICD < 0.005)
  friend bool operator==(const StarSimulatorSim&, const StarSimulatorSim&) = default;
};

struct StarSimulatorConfig {
  std::string driver{devices::kIcdAsciiDriver};  // as TurntableConfig::driver
  LinkConfig link =
      makeLinkConfig(devices::star_simulator_icd::kSerialBaud, devices::star_simulator_icd::kTcpPort);
  std::chrono::milliseconds replyTimeout{250};  // ICD: reply within 100 ms
  int retries = 2;
  StarSimulatorSim sim;
  StarSimulatorFaults faults;
  friend bool operator==(const StarSimulatorConfig&, const StarSimulatorConfig&) = default;
};

// The simulated sensor's physics, field for field as devices/sim/sensor_model.h takes it, with
// the paper's Table 1 as defaults except where reproducing the paper's measured figures (S-curve
// std 0.048 px, random error 0.0036 px) needs another value: sigma 0.333 px instead of 0.50 and
// the sensitive rectangle on the pixel's left side instead of its right (docs/simulated-sensor.md
// says why). The optics and the pixel are the devices' own types (analysis::SensorOptics,
// devices::sim::SensorPixelParams), their defaults here the `lab` preset's. The sensor's frame
// rate and exposure are SensorConfig's.
struct SensorPhotometry {
  int bandLoNm = 560;  // the sensor's band filter
  int bandHiNm = 820;
  double qeAtLo = 0.50;  // quantum efficiency at bandLoNm, linear to ...
  double qeAtHi = 0.30;  // ... bandHiNm (Table 1: 0.3 .. 0.5 over the band)
  double zeroPointScale = 1.0;
  double analogGain = 2.47;  // Table 1's "gain 2.47" (dimensionless)
  double fullWellE = 50000.0;
  int adcBits = 8;
  friend bool operator==(const SensorPhotometry&, const SensorPhotometry&) = default;
};

struct SensorNoise {
  bool shotNoise = true;
  double backgroundMeanGrey = 0.02;
  double backgroundStdGrey = 0.19;  // lab preset: temporal (with its DSNU the image's std is 0.20)
  double readNoiseE = 0.0;          // extra, in quadrature to the background std
  friend bool operator==(const SensorNoise&, const SensorNoise&) = default;
};

struct SensorOnBoard {
  double thresholdGrey = 2.0;
  int centroidWindowPx = 5;  // odd, centred on the brightest pixel
  double blendDistancePx = 3.0;
  friend bool operator==(const SensorOnBoard&, const SensorOnBoard&) = default;
};

struct SensorSim {
  devices::sim::SensorPreset preset = devices::sim::SensorPreset::Lab;  // what the defaults below are
  // Lab preset: principal point 511.8 px and a +0.04 deg mounting roll (ideal: 511.5, 0); an
  // L-shaped sensitive area cut at its high-x, low-y corner, sigma 0.325 px (Table 1: right
  // rectangle, 0.50; ideal: left, 0.333); astigmatism towards the field's edge.
  analysis::SensorOptics optics = devices::sim::SensorSimParams::lab().optics;
  devices::sim::SensorPixelParams pixel = devices::sim::SensorSimParams::lab().pixel;
  devices::sim::SensorPixelMapParams map = devices::sim::SensorSimParams::lab().map;
  devices::sim::SensorFieldOpticsParams field = devices::sim::SensorSimParams::lab().field;
  std::optional<double> designMagnitude = 4.0;  // the window check's star (Table 1: 4.0 Mv)
  SensorPhotometry photometry;
  SensorNoise noise;
  SensorOnBoard onBoard;
  double clockDriftPpm = 20.0;  // the sensor clock's rate error against the host's (|.| <= 100)
  bool windowOutput = false;    // test mode: type 0x02 raw windows after each star list
  int windowSidePx = 7;         // odd, 1 .. 15
  // Known-answer test mode (devices::sim::CentroidMode): "truth" reports the true image position
  // plus Normal(0, truthNoisePx) instead of the rendered centroid.
  devices::sim::CentroidMode centroidMode = devices::sim::CentroidMode::Rendered;
  double truthNoisePx = 0.0;  // 0 .. 1 px, truth mode only
  friend bool operator==(const SensorSim&, const SensorSim&) = default;
};

// A real sensor's photometric parameters (`[sensor.photometry]`, real sensors only), from its data
// sheet or a photon-transfer measurement: what the random error's Cramér-Rao bound needs beside
// the star's signal, which the analysis takes from the grey sums the sensor measured with every
// sample (docs/analysis-session.md, "Where the bound's numbers come from"). The keys and units
// follow [sensor.sim.pixel], [sensor.sim.noise] and [sensor.sim.on_board].
struct SensorDataSheet {
  double gainEPerGrey = 0.0;  // electrons per grey level (DN): the photon-transfer gain
  double readNoiseE = 0.0;    // rms per pixel, read and dark noise together
  double sigmaPx = 0.5;       // Gaussian PSF radius
  analysis::SensitiveArea area = analysis::SensitiveArea::Full;
  double fillFactor = 1.0;
  // Mean dark / background level per pixel above the bias, grey levels: in the ICD's grey sum
  // (raw grey, not background-subtracted) and a source of shot noise.
  double backgroundMeanGrey = 0.0;
  int centroidWindowPx = 5;  // odd
  friend bool operator==(const SensorDataSheet&, const SensorDataSheet&) = default;
};

struct SensorConfig {
  LinkConfig link = makeLinkConfig(devices::kSensorSerialBaud, devices::kSensorTcpPort);
  // Identity: the link carries none, so the bench file states it for the store's provenance.
  std::string model = "SB-SIM-1024";
  std::string serialNumber = "SIM-0001";
  double frameRateHz = 5.0;                      // 1 .. 50
  std::chrono::microseconds exposure{140000};    // <= the frame period
  std::chrono::milliseconds frameTimeout{1000};  // no frame for this long = link trouble
  SensorSim sim;
  SensorFaults faults;
  std::optional<SensorDataSheet> photometry;  // absent: a real sensor gets no Cramér-Rao bound

  std::chrono::duration<double> framePeriod() const {
    return std::chrono::duration<double>(1.0 / frameRateHz);
  }
  friend bool operator==(const SensorConfig&, const SensorConfig&) = default;
};

// [archive]: each session pushed to the lab's archive while it runs (docs/archive.md).
enum class ArchivePush { Manual, Position, End };  // after each position, at the end, never
inline constexpr auto kArchivePushNames = std::to_array<EnumName<ArchivePush>>(
    {{ArchivePush::Position, "position"}, {ArchivePush::End, "end"}, {ArchivePush::Manual, "manual"}});
static_assert(listsEveryEnumerator(kArchivePushNames));
struct ArchiveConfig {
  std::string url;  // postgresql://... without a password (the bench file is stored); "": none
  ArchivePush push = ArchivePush::Manual;
  friend bool operator==(const ArchiveConfig&, const ArchiveConfig&) = default;
};
std::string_view toString(ArchivePush push);

struct BenchConfig {
  std::string name = "sim";
  ClockKind clock = ClockKind::Simulated;
  std::uint64_t seed = 20130421;  // every simulated instrument's random source derives from it
  TurntableConfig turntable;
  StarSimulatorConfig starSimulator;
  SensorConfig sensor;
  ArchiveConfig archive;

  // True when every instrument is simulated in-process or replayed (the only cases simulated time is
  // allowed).
  bool allInProcess() const;
  // True when the instruments answer from a stored session (kind = "replay").
  bool replayed() const { return sensor.link.kind == LinkKind::Replay; }
  friend bool operator==(const BenchConfig&, const BenchConfig&) = default;
};

// The ICD's turntable resolution: commanded angles are multiples of it.
inline constexpr double kTurntableResolutionDeg = devices::turntable_icd::kResolutionDeg;

// The embedded default: simulated bench (equal to BenchConfig{}), in-process, simulated time, Table 1 of the
// paper, the `lab` sensor preset.
BenchConfig defaultBenchConfig();

// The simulated sensor's physics of a preset (devices::sim::SensorSimParams::preset), as the bench
// file's struct; the link-side fields (clock drift, window output) keep their defaults.
SensorSim sensorSimPreset(devices::sim::SensorPreset preset);

struct BenchParseOptions {
  // The sensor preset of a text without `[sensor.sim] preset`: "lab" for a bench file; "ideal" for a
  // bench text stored with a session recorded before presets existed (predatesSensorPresets).
  devices::sim::SensorPreset sensorPresetWhenUnset = devices::sim::SensorPreset::Lab;
};

// Sensor presets exist from software version 0.2.0: a session whose stored software version is a
// lower (or 0.1.x) MAJOR.MINOR.PATCH predates them, and its bench text is read with the `ideal`
// preset so that it keeps its meaning. An unparseable version ("test") does not predate them.
bool predatesSensorPresets(std::string_view softwareVersion);
inline constexpr std::string_view kFirstVersionWithSensorPresets = "0.2.0";

// Parses and validates a bench file's text. fileName is used in messages only. Every issue of the
// file is reported in one Errc::Config error, one line per issue ("file:line: key = value ...").
Result<BenchConfig> parseBenchConfig(std::string_view text, std::string_view fileName,
                                     const BenchParseOptions& options = {});
// Reads and parses a file; the path as given names it in messages.
Result<BenchConfig> loadBenchConfig(const std::filesystem::path& path);

// The geometry the analysis uses for the optics truth method, and validation to predict where the
// star images: the simulated sensor's optics for a simulated bench, the bench file's optics
// table for a real one (same keys), with the turntable's axis signs.
Result<analysis::BenchGeometry> benchGeometry(const BenchConfig& bench);
// The simulated sensor's parameters as devices/sim/sensor_model.h takes them: the bench file's
// [sensor] and [sensor.sim] tables and the turntable's axis signs (the same optics and signs as
// benchGeometry()); `seed` is its random stream's. What the program's wiring builds the simulated
// sensor from, and what the analysis takes the simulated sensor's photometry from.
devices::sim::SensorSimParams sensorSimParams(const BenchConfig& bench, std::uint64_t seed);
// The turntable axes' signs as the image axes see them (outer -> x, inner -> y).
analysis::ImageAxisSigns imageAxisSigns(const BenchConfig& bench);

// Reads a whole text file (Errc::NotFound / Errc::Io on failure). Shared by the config loaders.
Result<std::string> readTextFile(const std::filesystem::path& path);

}  // namespace sb::acq
