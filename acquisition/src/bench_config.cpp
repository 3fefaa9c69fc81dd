#include "acquisition/bench_config.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>

#include "config_reader.h"
#include "db/archive.h"

namespace sb::acq {

using detail::Range;
using detail::TableReader;

std::string_view toString(LinkKind kind) {
  return nameOf(kLinkKindNames, kind);
}

std::string_view toString(SimTransport transport) {
  return nameOf(kSimTransportNames, transport);
}

std::string_view toString(ArchivePush push) {
  return nameOf(kArchivePushNames, push);
}

std::string_view toString(ClockKind clock) {
  return nameOf(kClockKindNames, clock);
}

bool LinkFaults::any() const {
  return delayProbability > 0 || dropUnitProbability > 0 || linkDropProbability > 0 ||
         garbleSyncProbability > 0 || garbleLengthProbability > 0 || dropByteProbability > 0 ||
         garbleByteProbability > 0 || !delayUnits.empty() || !dropUnits.empty() || !dropBytes.empty() ||
         !garbleBytes.empty() || !linkDrops.empty();
}
bool TurntableFaults::any() const {
  return link.any() || !followingErrorAt.empty();
}
bool StarSimulatorFaults::any() const {
  return link.any() || !lampFailureAt.empty() || !overTemperatureAt.empty();
}
bool SensorFaults::any() const {
  return link.any() || starLostProbability > 0 || !starLostDuring.empty() || spuriousStarProbability > 0 ||
         droppedFrameProbability > 0 || !droppedFramesDuring.empty();
}

bool BenchConfig::allInProcess() const {
  const auto inProcess = [](const LinkConfig& link) {
    return (link.kind == LinkKind::Sim && link.simTransport == SimTransport::InProcess) ||
           link.kind == LinkKind::Replay;
  };
  return inProcess(turntable.link) && inProcess(starSimulator.link) && inProcess(sensor.link);
}

BenchConfig defaultBenchConfig() {
  return BenchConfig{};
}

// ---- Sensor presets and the lab sensor's keys (docs/simulated-sensor.md, "The lab preset") ----

SensorSim sensorSimPreset(devices::sim::SensorPreset preset) {
  const auto p = devices::sim::SensorSimParams::preset(preset);
  SensorSim s;
  s.preset = preset;
  s.optics = p.optics;
  s.pixel = p.pixel;
  s.noise.backgroundMeanGrey = p.noise.backgroundMeanGrey;
  s.noise.backgroundStdGrey = p.noise.backgroundStdGrey;
  s.map = p.map;
  s.field = p.field;
  s.designMagnitude = p.onBoard.designMagnitude;
  return s;
}

bool predatesSensorPresets(std::string_view softwareVersion) {
  const auto parse = [](std::string_view v, std::array<long, 3>& out) {
    std::size_t part = 0;
    std::string digits;
    for (std::size_t i = 0; i <= v.size(); ++i) {
      if (i == v.size() || v[i] == '.') {
        if (digits.empty() || part >= 3) return false;
        out[part++] = std::stol(digits);
        digits.clear();
      } else if (v[i] >= '0' && v[i] <= '9' && digits.size() < 9) {
        digits += v[i];
      } else {
        return false;
      }
    }
    return part == 3;
  };
  std::array<long, 3> version{}, first{};
  if (!parse(softwareVersion, version) || !parse(kFirstVersionWithSensorPresets, first)) return false;
  return version < first;
}

namespace {

// `preset` first (it sets the defaults every other key overrides), then the keys the presets
// added: [sensor.sim] design_magnitude, [sensor.sim.map], [sensor.sim.field]. Self-contained so
// that the effective-bench serializer can mirror it key for key.
void readSensorSimPreset(detail::TableReader& s, SensorSim& sim) {
  if (const auto name = s.string("preset")) {
    if (const auto preset = devices::sim::parseSensorPreset(*name)) {
      const SensorSim keep = sim;
      sim = sensorSimPreset(*preset);
      sim.clockDriftPpm = keep.clockDriftPpm;
      sim.windowOutput = keep.windowOutput;
      sim.windowSidePx = keep.windowSidePx;
      sim.centroidMode = keep.centroidMode;
      sim.truthNoisePx = keep.truthNoisePx;
    } else {
      s.bad("preset", "is not one of \"lab\", \"ideal\"");
    }
  }
}

void readSensorSimLabKeys(detail::TableReader& s, SensorSim& sim, ConfigIssues& issues,
                          const detail::SourceText& text) {
  using detail::Range;
  if (const auto m = s.number("design_magnitude")) {
    if (*m >= -2.0 && *m <= 12.0)
      sim.designMagnitude = *m;
    else
      s.bad("design_magnitude", "is outside -2 .. 12 mv");
  }
  if (const auto* t = s.table("map")) {
    detail::TableReader r(*t, "sensor.sim.map", issues, text);
    auto& m = sim.map;
    r.read("centre_scatter_px", m.centreScatterPx, Range{0.0, 0.1}, "px");
    r.read("shared_offset_x_px", m.sharedOffsetXPx, Range{-0.1, 0.1}, "px");
    r.read("shared_offset_y_px", m.sharedOffsetYPx, Range{-0.1, 0.1}, "px");
    r.read("fill_factor_scatter", m.fillFactorScatter, Range{0.0, 0.05}, "");
    r.read("prnu", m.prnu, Range{0.0, 0.2}, "");
    r.read("dsnu_grey", m.dsnuGrey, Range{0.0, 10.0}, "grey");
    r.read("hot_pixel_fraction", m.hotPixelFraction, Range{0.0, 0.01}, "");
    r.read("hot_pixel_grey", m.hotPixelGrey, Range{0.0, 1000.0}, "grey");
    if (const auto seed = r.integer("map_seed")) {
      if (*seed < 0)
        r.bad("map_seed", "must be >= 0 (0: derived from the bench seed)");
      else
        m.mapSeed = static_cast<std::uint64_t>(*seed);
    }
    r.finish();
  }
  if (const auto* t = s.table("field")) {
    detail::TableReader r(*t, "sensor.sim.field", issues, text);
    auto& f = sim.field;
    r.read("illumination_cos_power", f.illuminationCosPower, Range{0.0, 8.0}, "");
    r.read("vignetting_at_edge", f.vignettingAtEdge, Range{0.0, 1.0, false, true}, "");
    r.read("sigma_growth_at_edge", f.sigmaGrowthAtEdge, Range{-0.5, 5.0}, "");
    r.read("coma_weight_at_edge", f.comaWeightAtEdge, Range{0.0, 0.5}, "");
    r.read("coma_shift_at_edge_px", f.comaShiftAtEdgePx, Range{-3.0, 3.0}, "px");
    r.read("coma_sigma_px", f.comaSigmaPx, Range{0.05, 5.0}, "px");
    r.read("astigmatism_on_axis", f.astigmatismOnAxis, Range{-0.4, 0.4}, "");
    r.read("astigmatism_at_edge", f.astigmatismAtEdge, Range{-0.4, 0.4}, "");
    r.read("focal_plane_tilt_at_edge", f.focalPlaneTiltAtEdge, Range{-0.5, 0.5}, "");
    r.finish();
  }
}

}  // namespace

Result<analysis::BenchGeometry> benchGeometry(const BenchConfig& bench) {
  const auto params =
      analysis::BenchGeometryParams::fromOptics(bench.sensor.sim.optics, imageAxisSigns(bench));
  if (!params) return tl::unexpected(params.error());
  return analysis::BenchGeometry::create(*params);
}

devices::sim::SensorSimParams sensorSimParams(const BenchConfig& bench, std::uint64_t seed) {
  const SensorSim& c = bench.sensor.sim;
  devices::sim::SensorSimParams p;
  p.optics = c.optics;
  p.axisSigns = imageAxisSigns(bench);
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
  p.onBoard.centroidMode = c.centroidMode;
  p.onBoard.truthNoisePx = c.truthNoisePx;
  p.timing.frameRateHz = bench.sensor.frameRateHz;
  p.timing.exposure = bench.sensor.exposure;
  p.timing.clockDriftPpm = c.clockDriftPpm;
  p.seed = seed;
  return p;
}

analysis::ImageAxisSigns imageAxisSigns(const BenchConfig& bench) {
  return {bench.turntable.outer.sign, bench.turntable.inner.sign};
}

Result<std::string> readTextFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return fail(Errc::NotFound, path.string() + ": no such file");
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    return fail(Errc::Io, path.string() + ": is not a regular file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(Errc::Io, path.string() + ": cannot be opened for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return fail(Errc::Io, path.string() + ": read failed");
  return text.str();
}

namespace {

constexpr Range kProbability{0.0, 1.0};
constexpr Range kDelayMs{0.0, 600000.0};

struct InstrumentDefaults {
  bool parportAllowed;
};

// kind = "replay": which stored session answers (docs/configuration.md, "Replayed instruments").
void readReplayLink(TableReader& r, LinkConfig& link) {
  if (const auto store = r.string("store")) {
    if (store->empty())
      r.bad("store", "must name a session store (SQLite file)");
    else
      link.replayStore = *store;
  } else if (!r.has("store")) {
    r.missing("store", "the session store holding the session, for kind = \"replay\"");
  }
  if (const auto session = r.integer("session")) {
    if (*session < 1)
      r.bad("session", "must be a session number (>= 1)");
    else
      link.replaySession = *session;
  } else if (!r.has("session")) {
    r.missing("session", "the session number to replay, for kind = \"replay\"");
  }
}

// A replayed instrument answers from the same record as the others: all three or none, one session.
void checkReplayLinks(const BenchConfig& cfg, ConfigIssues& issues) {
  const std::pair<std::string_view, const LinkConfig*> links[] = {{"turntable", &cfg.turntable.link},
                                                                  {"star_simulator", &cfg.starSimulator.link},
                                                                  {"sensor", &cfg.sensor.link}};
  const LinkConfig* first = nullptr;
  for (const auto& [name, link] : links) {
    if (link->kind == LinkKind::Replay && first == nullptr) first = link;
  }
  if (first == nullptr) return;
  for (const auto& [name, link] : links) {
    if (link->kind != LinkKind::Replay) {
      issues.add(0, 0, fmt::format("{}.kind", name),
                 fmt::format("{}.kind = \"{}\": a replayed bench replays every instrument (kind = "
                             "\"replay\" in [turntable], [star_simulator] and [sensor])",
                             name, toString(link->kind)));
    } else if (link->replayStore != first->replayStore || link->replaySession != first->replaySession) {
      issues.add(0, 0, fmt::format("{}.session", name),
                 fmt::format("{}.store / {}.session: every replayed instrument must name the same store "
                             "and session",
                             name, name));
    }
  }
}

// The link part of an instrument table. Returns the kind read (Sim when absent or wrong, so
// that the sim tables are still checked).
void readLink(TableReader& r, LinkConfig& link, const InstrumentDefaults& what) {
  if (!r.has("kind")) {
    r.missing("kind", what.parportAllowed ? "\"sim\", \"serial\", \"tcp\", \"parport\" or \"replay\""
                                          : "\"sim\", \"serial\", \"tcp\" or \"replay\"");
  } else if (what.parportAllowed) {
    r.choice("kind", link.kind, kLinkKindNames);
  } else {
    r.choice("kind", link.kind, kLinkKindNames, [](LinkKind k) { return k != LinkKind::Parport; });
  }
  r.readMs("connect_timeout_ms", link.connectTimeout, Range{1.0, 60000.0});
  r.read("trace", link.trace);

  switch (link.kind) {
    case LinkKind::Sim:
      r.choice("transport", link.simTransport, kSimTransportNames);
      if (link.simTransport == SimTransport::Tcp) {
        // 0: the program picks a free port and tells the driver.
        r.read("port", link.tcp.port, Range{0.0, 65535.0}, "");
      } else if (link.simTransport == SimTransport::Pty) {
        r.read("pty_link", link.ptyLink);
      }
      break;
    case LinkKind::Serial: {
      if (const auto path = r.string("path")) {
        const bool byUsb = path->rfind("usb-serial:", 0) == 0 && path->size() > 11;
        const bool byFile = path->rfind("/dev/", 0) == 0 && path->size() > 5;
        if (byUsb || byFile) {
          link.serial.path = *path;
        } else {
          r.bad("path", "must be a device file (\"/dev/ttyUSB0\") or \"usb-serial:<SERIAL>\"");
        }
      } else if (!r.has("path")) {
        r.missing("path", "a device file or \"usb-serial:<SERIAL>\" for kind = \"serial\"");
      }
      r.read("baud", link.serial.baud, Range{300.0, 4000000.0}, "baud");
      break;
    }
    case LinkKind::Tcp:
      if (const auto host = r.string("host")) {
        if (host->empty())
          r.bad("host", "must not be empty");
        else
          link.tcp.host = *host;
      } else if (!r.has("host")) {
        r.missing("host", "host name or address for kind = \"tcp\"");
      }
      r.read("port", link.tcp.port, Range{1.0, 65535.0}, "");
      break;
    case LinkKind::Parport:
      if (const auto device = r.string("device")) {
        if (device->rfind("/dev/", 0) == 0 && device->size() > 5)
          link.parportDevice = *device;
        else
          r.bad("device", "must be a device file such as \"/dev/parport0\"");
      }
      break;
    case LinkKind::Replay:
      readReplayLink(r, link);
      break;
  }
}

// `driver`: a name the registry knows; a simulated instrument speaks the ICD's dialect only, so a
// simulated bench never pretends to test another controller's driver. Read after the link.
void readDriver(TableReader& r, std::string& driver, const LinkConfig& link,
                const std::vector<std::string>& known, std::string_view instrument) {
  const auto name = r.string("driver");
  if (!name) return;
  if (std::find(known.begin(), known.end(), *name) == known.end()) {
    r.bad("driver", fmt::format("is not a {} driver of this build (known: {})", instrument,
                                devices::quotedList(known)));
  } else if (link.kind == LinkKind::Sim && *name != devices::kIcdAsciiDriver) {
    r.bad("driver", fmt::format("cannot drive the simulated {}: it speaks \"{}\" only", instrument,
                                devices::kIcdAsciiDriver));
  } else {
    driver = *name;
  }
}

// Simulation and fault tables make sense only for a simulated instrument; elsewhere they are an
// error, not ignored, so that a lab file never believes it injects faults into real hardware.
const toml::table* simOnlyTable(TableReader& r, const LinkConfig& link, std::string_view key) {
  const toml::table* t = r.table(key);
  if (t && link.kind != LinkKind::Sim) {
    r.bad(key, "applies only to kind = \"sim\" (this instrument is kind = \"" +
                   std::string(toString(link.kind)) + "\")");
    return nullptr;
  }
  return t;
}

// [n, n, ...] of 1-based counts.
void readCounts(TableReader& r, std::string_view key, std::vector<std::uint64_t>& out) {
  const auto* list = r.array(key);
  if (!list) return;
  std::vector<std::uint64_t> values;
  for (const auto& element : *list) {
    const auto* i = element.as_integer();
    if (!i || i->get() < 1) {
      r.bad(key, "must be a list of counts >= 1");
      return;
    }
    values.push_back(static_cast<std::uint64_t>(i->get()));
  }
  out = std::move(values);
}

// [t, t, ...] of instants in ms >= 0.
void readInstants(TableReader& r, std::string_view key, std::vector<std::chrono::milliseconds>& out) {
  const auto* list = r.array(key);
  if (!list) return;
  std::vector<std::chrono::milliseconds> values;
  for (const auto& element : *list) {
    const auto* i = element.as_integer();
    if (!i || i->get() < 0) {
      r.bad(key, "must be a list of instants in whole ms >= 0");
      return;
    }
    values.push_back(std::chrono::milliseconds{i->get()});
  }
  out = std::move(values);
}

// [[a, b], ...] of whole ms >= 0; `ordered` requires a < b (from, to).
bool readPairs(TableReader& r, std::string_view key, std::vector<std::pair<std::int64_t, std::int64_t>>& out,
               bool ordered, const char* shape) {
  const auto* list = r.array(key);
  if (!list) return false;
  std::vector<std::pair<std::int64_t, std::int64_t>> values;
  for (const auto& element : *list) {
    const auto* pair = element.as_array();
    const bool ok = pair && pair->size() == 2 && (*pair)[0].is_integer() && (*pair)[1].is_integer();
    const std::int64_t a = ok ? (*pair)[0].as_integer()->get() : 0;
    const std::int64_t b = ok ? (*pair)[1].as_integer()->get() : 0;
    if (!ok || a < 0 || b < 0 || (ordered && a >= b)) {
      r.bad(key, std::string("must be a list of ") + shape + " in whole ms");
      return false;
    }
    values.emplace_back(a, b);
  }
  out = std::move(values);
  return true;
}

void readTimeWindows(TableReader& r, std::string_view key, std::vector<TimeWindow>& out) {
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;
  if (!readPairs(r, key, pairs, true, "[from_ms, to_ms] pairs with from < to")) return;
  out.clear();
  for (const auto& [a, b] : pairs)
    out.push_back(TimeWindow{std::chrono::milliseconds{a}, std::chrono::milliseconds{b}});
}

void readLinkFaults(TableReader& f, LinkFaults& link, bool sensor) {
  f.read("delay_probability", link.delayProbability, kProbability, "");
  f.readMs("delay_ms", link.delay, kDelayMs);
  f.read("drop_probability", link.dropUnitProbability, kProbability, "");
  f.read("link_drop_probability", link.linkDropProbability, kProbability, "");
  f.readMs("link_drop_ms", link.linkDropDuration, kDelayMs);
  if (sensor) {
    f.read("garble_sync_probability", link.garbleSyncProbability, kProbability, "");
    f.read("garble_length_probability", link.garbleLengthProbability, kProbability, "");
  }
  f.read("drop_byte_probability", link.dropByteProbability, kProbability, "");
  f.read("garble_byte_probability", link.garbleByteProbability, kProbability, "");
  readCounts(f, "delay_units", link.delayUnits);
  readCounts(f, "drop_units", link.dropUnits);
  readCounts(f, "drop_bytes", link.dropBytes);
  readCounts(f, "garble_bytes", link.garbleBytes);
  std::vector<std::pair<std::int64_t, std::int64_t>> drops;
  if (readPairs(f, "link_drops", drops, false, "[at_ms, duration_ms] pairs")) {
    link.linkDrops.clear();
    for (const auto& [at, duration] : drops) {
      link.linkDrops.push_back(
          TimedLinkDrop{std::chrono::milliseconds{at}, std::chrono::milliseconds{duration}});
    }
  }
}

void readAxis(const toml::table& t, const std::string& path, AxisConfig& axis, Range hardLimits,
              ConfigIssues& issues, const detail::SourceText& text) {
  TableReader r(t, path, issues, text);
  if (const auto sign = r.integer("sign")) {
    if (*sign == 1 || *sign == -1)
      axis.sign = static_cast<int>(*sign);
    else
      r.bad("sign", "must be 1 or -1");
  }
  r.read("min_deg", axis.limits.minDeg, hardLimits, "deg");
  r.read("max_deg", axis.limits.maxDeg, hardLimits, "deg");
  if (axis.limits.minDeg >= axis.limits.maxDeg) {
    r.bad(r.has("max_deg") ? "max_deg" : "min_deg", "leaves no range: min_deg must be below max_deg");
  }
  r.read("rate_deg_s", axis.profile.rateDegPerS, Range{0.0, 50.0, true, false}, "deg/s");
  r.read("accel_deg_s2", axis.profile.accelDegPerS2, Range{0.0, 200.0, true, false}, "deg/s^2");
  r.read("window_deg", axis.profile.windowDeg, Range{0.0, 1.0, true, false}, "deg");
  r.readMs("dwell_ms", axis.profile.dwell, Range{0.0, 10000.0});
  r.finish();
}

void readTurntable(const toml::table& t, TurntableConfig& cfg, const devices::DriverRegistry& drivers,
                   ConfigIssues& issues, const detail::SourceText& text) {
  TableReader r(t, "turntable", issues, text);
  readLink(r, cfg.link, {false});
  readDriver(r, cfg.driver, cfg.link, drivers.turntableNames(), "turntable");
  r.readMs("reply_timeout_ms", cfg.replyTimeout, Range{1.0, 10000.0});
  r.readMs("reset_timeout_ms", cfg.resetTimeout, Range{1.0, 60000.0});
  r.read("retries", cfg.retries, Range{0.0, 10.0}, "");
  // The controller's limits are the ICD's defaults; a bench file may narrow (or, for another
  // controller, move) them within one turn.
  if (const auto* outer = r.table("outer"))
    readAxis(*outer, "turntable.outer", cfg.outer, Range{-360.0, 360.0}, issues, text);
  if (const auto* inner = r.table("inner"))
    readAxis(*inner, "turntable.inner", cfg.inner, Range{-180.0, 180.0}, issues, text);

  if (const auto* sim = simOnlyTable(r, cfg.link, "sim")) {
    TableReader s(*sim, "turntable.sim", issues, text);
    constexpr Range kErr{-60.0, 60.0};
    s.read("angle_error", cfg.sim.angleErrorEnabled);
    s.read("outer_error_min_arcsec", cfg.sim.outerErrorMinArcsec, kErr, "arcsec");
    s.read("outer_error_max_arcsec", cfg.sim.outerErrorMaxArcsec, kErr, "arcsec");
    s.read("inner_error_min_arcsec", cfg.sim.innerErrorMinArcsec, kErr, "arcsec");
    s.read("inner_error_max_arcsec", cfg.sim.innerErrorMaxArcsec, kErr, "arcsec");
    s.read("vibration_arcsec_per_deg_s2", cfg.sim.vibrationArcsecPerDegS2, Range{0.0, 10.0},
           "arcsec/(deg/s^2)");
    s.readMs("vibration_tau_ms", cfg.sim.vibrationTau, Range{1.0, 10000.0});
    s.read("vibration_hz", cfg.sim.vibrationHz, Range{0.01, 1000.0}, "Hz");
    if (cfg.sim.outerErrorMinArcsec > cfg.sim.outerErrorMaxArcsec) {
      s.bad("outer_error_max_arcsec", "is below outer_error_min_arcsec");
    }
    if (cfg.sim.innerErrorMinArcsec > cfg.sim.innerErrorMaxArcsec) {
      s.bad("inner_error_max_arcsec", "is below inner_error_min_arcsec");
    }
    s.finish();
  }
  if (const auto* faults = simOnlyTable(r, cfg.link, "faults")) {
    TableReader f(*faults, "turntable.faults", issues, text);
    readLinkFaults(f, cfg.faults.link, false);
    f.choice("following_error_axis", cfg.faults.followingErrorAxis,
             {{"outer", devices::Axis::Outer}, {"inner", devices::Axis::Inner}});
    readInstants(f, "following_error_at_ms", cfg.faults.followingErrorAt);
    f.finish();
  }
  r.finish();
}

void readStarSimulator(const toml::table& t, StarSimulatorConfig& cfg, const devices::DriverRegistry& drivers,
                       ConfigIssues& issues, const detail::SourceText& text) {
  TableReader r(t, "star_simulator", issues, text);
  readLink(r, cfg.link, {false});
  readDriver(r, cfg.driver, cfg.link, drivers.starSimulatorNames(), "star simulator");
  r.readMs("reply_timeout_ms", cfg.replyTimeout, Range{1.0, 10000.0});
  r.read("retries", cfg.retries, Range{0.0, 10.0}, "");
  if (const auto* sim = simOnlyTable(r, cfg.link, "sim")) {
    TableReader s(*sim, "star_simulator.sim", issues, text);
    s.readMs("settle_ms", cfg.sim.settle, Range{0.0, 5000.0});  // ICD: 5.0 s at most
    s.readMs("settle_jitter_ms", cfg.sim.settleJitter, Range{0.0, 5000.0});
    s.read("magnitude_offset", cfg.sim.magnitudeOffset, Range{-1.0, 1.0}, "mv");
    s.read("flux_stability_sigma", cfg.sim.fluxStabilitySigma, Range{0.0, 0.5}, "");
    s.finish();
  }
  if (const auto* faults = simOnlyTable(r, cfg.link, "faults")) {
    TableReader f(*faults, "star_simulator.faults", issues, text);
    readLinkFaults(f, cfg.faults.link, false);
    readInstants(f, "lamp_failure_at_ms", cfg.faults.lampFailureAt);
    readInstants(f, "over_temperature_at_ms", cfg.faults.overTemperatureAt);
    f.finish();
  }
  r.finish();
}

void readSensorSim(const toml::table& t, SensorSim& sim, ConfigIssues& issues,
                   const detail::SourceText& text) {
  TableReader s(t, "sensor.sim", issues, text);
  readSensorSimPreset(s, sim);
  readSensorSimLabKeys(s, sim, issues, text);
  s.read("clock_drift_ppm", sim.clockDriftPpm, Range{-100.0, 100.0}, "ppm");
  s.read("window_output", sim.windowOutput);
  if (const auto side = s.integer("window_side_px")) {
    if (*side >= 1 && *side <= 15 && *side % 2 == 1)
      sim.windowSidePx = static_cast<int>(*side);
    else
      s.bad("window_side_px", "must be odd and inside 1 .. 15 px");
  }
  s.choice(
      "centroid_mode", sim.centroidMode,
      {{"rendered", devices::sim::CentroidMode::Rendered}, {"truth", devices::sim::CentroidMode::Truth}});
  s.read("truth_noise_px", sim.truthNoisePx, Range{0.0, 1.0}, "px");
  if (sim.centroidMode == devices::sim::CentroidMode::Rendered && sim.truthNoisePx != 0.0)
    s.bad("truth_noise_px", "applies only to centroid_mode = \"truth\"");
  constexpr Range kSmallAngle{-5.0, 5.0};
  if (const auto* o = s.table("optics")) {
    TableReader r(*o, "sensor.sim.optics", issues, text);
    auto& optics = sim.optics;
    r.read("fov_deg", optics.fieldOfViewDeg, Range{0.0, 120.0, true, true}, "deg");
    r.read("detector_px", optics.detectorPx, Range{16.0, 4096.0}, "px");
    r.read("pitch_um", optics.pixelPitchUm, Range{0.0, 100.0, true, false}, "um");
    const Range principal{0.0, static_cast<double>(optics.detectorPx - 1)};
    r.read("principal_x_px", optics.principalXPx, principal, "px");
    r.read("principal_y_px", optics.principalYPx, principal, "px");
    r.read("mount_x_deg", optics.mountXDeg, kSmallAngle, "deg");
    r.read("mount_y_deg", optics.mountYDeg, kSmallAngle, "deg");
    r.read("mount_z_deg", optics.mountZDeg, kSmallAngle, "deg");
    r.read("k1", optics.distortion.k1, Range{-1.0, 1.0}, "");
    r.read("k2", optics.distortion.k2, Range{-1.0, 1.0}, "");
    r.read("collimator_azimuth_deg", optics.collimatorAzimuthDeg, kSmallAngle, "deg");
    r.read("collimator_elevation_deg", optics.collimatorElevationDeg, kSmallAngle, "deg");
    r.read("aperture_mm", optics.apertureMm, Range{0.0, 1000.0, true, false}, "mm");
    r.read("transmission", optics.transmission, Range{0.0, 1.0, true, false}, "");
    r.finish();
  }
  if (const auto* p = s.table("pixel")) {
    TableReader r(*p, "sensor.sim.pixel", issues, text);
    auto& pixel = sim.pixel;
    r.read("sigma_px", pixel.sigmaPx, Range{0.05, 5.0}, "px");
    if (const auto area = r.string("sensitive_area")) {
      if (const auto parsed = analysis::parseSensitiveArea(*area))
        pixel.area = *parsed;
      else
        r.bad("sensitive_area",
              "is not one of \"full\", \"left\", \"right\", \"top\", \"bottom\", \"centred-square\", "
              "\"l-shape\"");
    }
    r.read("fill_factor", pixel.fillFactor, Range{0.0, 1.0, true, false}, "");
    r.read("l_shape_aspect", pixel.lShapeAspect, Range{0.1, 10.0}, "");
    r.read("mirror_y", pixel.mirrorY);
    r.finish();
  }
  if (const auto* p = s.table("photometry")) {
    TableReader r(*p, "sensor.sim.photometry", issues, text);
    auto& ph = sim.photometry;
    r.read("band_lo_nm", ph.bandLoNm, Range{300.0, 1100.0}, "nm");
    r.read("band_hi_nm", ph.bandHiNm, Range{300.0, 1100.0}, "nm");
    if (ph.bandLoNm >= ph.bandHiNm)
      r.bad(r.has("band_hi_nm") ? "band_hi_nm" : "band_lo_nm", "leaves an empty band (lo must be < hi)");
    r.read("qe_at_lo", ph.qeAtLo, Range{0.0, 1.0}, "");
    r.read("qe_at_hi", ph.qeAtHi, Range{0.0, 1.0}, "");
    r.read("zero_point_scale", ph.zeroPointScale, Range{0.0, 1000.0, true, false}, "");
    r.read("gain", ph.analogGain, Range{0.0, 1000.0, true, false}, "");
    r.read("full_well_e", ph.fullWellE, Range{0.0, 1e8, true, false}, "e-");
    r.read("adc_bits", ph.adcBits, Range{1.0, 16.0}, "bits");
    r.finish();
  }
  if (const auto* n = s.table("noise")) {
    TableReader r(*n, "sensor.sim.noise", issues, text);
    auto& noise = sim.noise;
    r.read("shot_noise", noise.shotNoise);
    r.read("background_mean_grey", noise.backgroundMeanGrey, Range{0.0, 1000.0}, "grey");
    r.read("background_std_grey", noise.backgroundStdGrey, Range{0.0, 1000.0}, "grey");
    r.read("read_noise_e", noise.readNoiseE, Range{0.0, 1e6}, "e-");
    r.finish();
  }
  if (const auto* b = s.table("on_board")) {
    TableReader r(*b, "sensor.sim.on_board", issues, text);
    auto& ob = sim.onBoard;
    r.read("threshold_grey", ob.thresholdGrey, Range{0.0, 65535.0}, "grey");
    if (const auto window = r.integer("centroid_window_px")) {
      if (*window >= 3 && *window <= 15 && *window % 2 == 1)
        ob.centroidWindowPx = static_cast<int>(*window);
      else
        r.bad("centroid_window_px", "must be odd and inside 3 .. 15 px");
    }
    r.read("blend_distance_px", ob.blendDistancePx, Range{0.0, 100.0}, "px");
    r.finish();
  }
  s.finish();
}

// [sensor.photometry]: a real sensor's data sheet. The table says the lab knows its sensor, so the
// three figures without a usable default (gain, read noise, PSF width) are required in it.
void readSensorDataSheet(const toml::table& t, SensorDataSheet& sheet, ConfigIssues& issues,
                         const detail::SourceText& text) {
  TableReader r(t, "sensor.photometry", issues, text);
  if (!r.has("gain_e_per_grey"))
    r.missing("gain_e_per_grey",
              "electrons per grey level (DN), from the data sheet or a photon-transfer curve");
  r.read("gain_e_per_grey", sheet.gainEPerGrey, Range{0.0, 1e6, true, false}, "e-/grey");
  if (!r.has("read_noise_e")) r.missing("read_noise_e", "the read (and dark) noise, e- rms per pixel");
  r.read("read_noise_e", sheet.readNoiseE, Range{0.0, 1e6}, "e-");
  if (!r.has("sigma_px")) r.missing("sigma_px", "the Gaussian PSF radius, px");
  r.read("sigma_px", sheet.sigmaPx, Range{0.05, 5.0}, "px");
  if (const auto area = r.string("sensitive_area")) {
    if (const auto parsed = analysis::parseSensitiveArea(*area))
      sheet.area = *parsed;
    else
      r.bad("sensitive_area",
            "is not one of \"full\", \"left\", \"right\", \"top\", \"bottom\", \"centred-square\", "
            "\"l-shape\"");
  }
  r.read("fill_factor", sheet.fillFactor, Range{0.0, 1.0, true, false}, "");
  // The pixel model's one refused combination (analysis::PixelResponse::make), named at the key to fix.
  if (sheet.area == analysis::SensitiveArea::Full && sheet.fillFactor < 1.0) {
    if (r.has("sensitive_area"))
      r.bad("sensitive_area", "is the whole pixel, which needs fill_factor = 1");
    else
      r.bad("fill_factor", "is below 1: give sensitive_area, the shape of the pixel's sensitive part");
  }
  r.read("background_mean_grey", sheet.backgroundMeanGrey, Range{0.0, 65535.0}, "grey");
  if (const auto window = r.integer("centroid_window_px")) {
    if (*window >= 3 && *window <= 63 && *window % 2 == 1)
      sheet.centroidWindowPx = static_cast<int>(*window);
    else
      r.bad("centroid_window_px", "must be odd and inside 3 .. 63 px");
  }
  r.finish();
}

void readSensor(const toml::table& t, SensorConfig& cfg, ConfigIssues& issues,
                const detail::SourceText& text) {
  TableReader r(t, "sensor", issues, text);
  readLink(r, cfg.link, {true});
  if (const auto model = r.string("model")) {
    if (model->empty())
      r.bad("model", "must not be empty");
    else
      cfg.model = *model;
  }
  if (const auto serial = r.string("serial_number")) {
    if (serial->empty())
      r.bad("serial_number", "must not be empty");
    else
      cfg.serialNumber = *serial;
  }
  r.read("frame_rate_hz", cfg.frameRateHz, Range{1.0, 50.0}, "Hz");
  if (const auto exposureMs = r.number("exposure_ms")) {
    const double periodMs = 1000.0 / cfg.frameRateHz;
    if (*exposureMs <= 0.0) {
      r.bad("exposure_ms", "must be > 0 ms");
    } else if (*exposureMs > periodMs + 1e-9) {
      r.bad("exposure_ms", "is longer than the frame period " + detail::formatNumber(periodMs) +
                               " ms at frame_rate_hz = " + detail::formatNumber(cfg.frameRateHz));
    } else {
      cfg.exposure = std::chrono::microseconds{static_cast<long long>(*exposureMs * 1000.0 + 0.5)};
    }
  } else {
    // The default exposure must still fit a faster frame rate.
    const double periodUs = 1e6 / cfg.frameRateHz;
    if (static_cast<double>(cfg.exposure.count()) > periodUs + 1e-6 && r.has("frame_rate_hz")) {
      r.bad("frame_rate_hz",
            "makes the frame period shorter than the default exposure of 140 ms: set exposure_ms");
    }
  }
  r.readMs("frame_timeout_ms", cfg.frameTimeout, Range{1.0, 60000.0});
  if (static_cast<double>(cfg.frameTimeout.count()) <= 1000.0 / cfg.frameRateHz) {
    r.bad(r.has("frame_timeout_ms") ? "frame_timeout_ms" : "frame_rate_hz",
          "leaves frame_timeout_ms (" + std::to_string(cfg.frameTimeout.count()) +
              " ms) no longer than one frame period");
  }
  if (const auto* sim = simOnlyTable(r, cfg.link, "sim")) readSensorSim(*sim, cfg.sim, issues, text);
  if (const auto* sheet = r.table("photometry")) {
    // The simulated sensor's photometry is its own ([sensor.sim]): a second source would disagree.
    if (cfg.link.kind == LinkKind::Sim) {
      r.bad("photometry",
            "applies only to a real sensor (kind = \"serial\", \"tcp\" or \"parport\"); the simulated "
            "sensor's photometry is [sensor.sim]'s");
    } else {
      readSensorDataSheet(*sheet, cfg.photometry.emplace(), issues, text);
    }
  }
  if (const auto* faults = simOnlyTable(r, cfg.link, "faults")) {
    TableReader f(*faults, "sensor.faults", issues, text);
    auto& sf = cfg.faults;
    readLinkFaults(f, sf.link, true);
    f.read("star_lost_probability", sf.starLostProbability, kProbability, "");
    readTimeWindows(f, "star_lost_during_ms", sf.starLostDuring);
    f.read("spurious_star_probability", sf.spuriousStarProbability, kProbability, "");
    f.read("spurious_star_dx_px", sf.spuriousStarDxPx, Range{-24.0, 24.0}, "px");
    f.read("spurious_star_dy_px", sf.spuriousStarDyPx, Range{-24.0, 24.0}, "px");
    f.read("spurious_star_magnitude", sf.spuriousStarMagnitude, Range{-1.0, 8.0}, "mv");
    f.read("dropped_frame_probability", sf.droppedFrameProbability, kProbability, "");
    readTimeWindows(f, "dropped_frames_during_ms", sf.droppedFramesDuring);
    f.finish();
  }
  r.finish();
}

// The text is stored with every session: a password there would be in every copy of the store.
void readArchive(const toml::table& t, ArchiveConfig& cfg, ConfigIssues& issues,
                 const detail::SourceText& source) {
  TableReader a(t, "archive", issues, source);
  a.read("url", cfg.url);
  if (!cfg.url.empty() && !db::archive::isArchiveUrl(cfg.url)) {
    a.bad("url", "must be a postgresql:// URL");
  } else if (const std::string redacted = db::archive::redactUrl(cfg.url); redacted != cfg.url) {
    // Not bad(): it would quote the value, password and all, into the message.
    issues.add(static_cast<int>(t.get("url")->source().begin.line), 0, "archive.url",
               fmt::format("archive.url = \"{}\" holds a password, and the bench file is stored with every "
                           "session: give it in ~/.pgpass, a service file or PGPASSWORD",
                           redacted));
  }
  a.choice("push", cfg.push, kArchivePushNames);
  if (cfg.push != ArchivePush::Manual && cfg.url.empty()) a.missing("url", "push needs the archive");
  a.finish();
}

}  // namespace

Result<BenchConfig> parseBenchConfig(std::string_view text, std::string_view fileName,
                                     const BenchParseOptions& options) {
  ConfigIssues issues{std::string(fileName)};
  const auto root = detail::parseToml(text, issues);
  if (!root) return tl::unexpected(issues.toError());
  const detail::SourceText source(text);

  BenchConfig cfg = defaultBenchConfig();
  cfg.sensor.sim = sensorSimPreset(options.sensorPresetWhenUnset);
  TableReader r(*root, "", issues, source);
  const toml::table* benchTable = r.table("bench");
  const devices::DriverRegistry drivers = devices::standardDrivers();
  if (const auto* t = r.table("turntable")) readTurntable(*t, cfg.turntable, drivers, issues, source);
  if (const auto* t = r.table("star_simulator"))
    readStarSimulator(*t, cfg.starSimulator, drivers, issues, source);
  if (const auto* t = r.table("sensor")) readSensor(*t, cfg.sensor, issues, source);
  if (const auto* t = r.table("archive")) readArchive(*t, cfg.archive, issues, source);
  r.finish();
  checkReplayLinks(cfg, issues);

  // [bench] last: whether simulated time is allowed depends on the instruments.
  cfg.clock = cfg.allInProcess() ? ClockKind::Simulated : ClockKind::Steady;
  if (benchTable) {
    TableReader b(*benchTable, "bench", issues, source);
    if (const auto name = b.string("name")) {
      if (name->empty())
        b.bad("name", "must not be empty");
      else
        cfg.name = *name;
    }
    ClockKind wanted = cfg.clock;
    b.choice("clock", wanted, kClockKindNames);
    if (wanted == ClockKind::Simulated && !cfg.allInProcess()) {
      b.bad("clock",
            "needs every instrument kind = \"sim\" with transport = \"inprocess\" (or all replayed)");
    } else {
      cfg.clock = wanted;
    }
    if (const auto seed = b.integer("seed")) {
      if (*seed < 0)
        b.bad("seed", "must be >= 0");
      else
        cfg.seed = static_cast<std::uint64_t>(*seed);
    }
    b.finish();
  }

  if (!issues.empty()) return tl::unexpected(issues.toError());
  return cfg;
}

Result<BenchConfig> loadBenchConfig(const std::filesystem::path& path) {
  auto text = readTextFile(path);
  if (!text) return tl::unexpected(text.error());
  return parseBenchConfig(*text, path.string());
}

}  // namespace sb::acq
