// `starbench ports`, `check`, `move AXIS DEG`, `monitor`: the bench by hand, through the same
// wiring and drivers a campaign uses.

#include <fmt/core.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "acquisition/motion_limits.h"
#include "commands.h"
#include "devices/real_time_pacer.h"
#include "devices/sensor_frames.h"
#include "devices/serial_ports.h"
#include "signals.h"
#include "wiring.h"

namespace sb::app {
namespace {

using namespace std::chrono_literals;

struct BenchArgs {
  CommonArgs common;
  std::string axis;
  std::string angle;  // as typed: parsed by parseDecimalDeg(), not by CLI11 (which takes 0x10)
  int frames = 20;
  bool follow = false;
};

// A plain decimal angle: optional sign, digits with at most one '.', optional exponent. No hex
// (CLI11's number parsing reads "0x10" as 16 and "0x1p4" as a hex float), no nan / inf, nothing
// after the number, nothing beyond a double.
std::optional<double> parseDecimalDeg(std::string_view text) {
  std::size_t i = 0;
  const auto digits = [&] {
    const std::size_t from = i;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i;
    return i - from;
  };
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
  std::size_t mantissa = digits();
  if (i < text.size() && text[i] == '.') {
    ++i;
    mantissa += digits();
  }
  if (mantissa == 0) return std::nullopt;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
    if (digits() == 0) return std::nullopt;
  }
  if (i != text.size()) return std::nullopt;
  // from_chars takes no leading '+'; the grammar above leaves it nothing else to refuse but range.
  const std::string_view number = text.front() == '+' ? text.substr(1) : text;
  double value = 0.0;
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), value);
  if (ec != std::errc() || end != number.data() + number.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

int listPorts() {
  auto lister = devices::makeSystemPortLister();
  auto ports = lister->list();
  if (!ports) return reportError("ports", ports.error());
  if (ports->empty()) fmt::print("no serial ports found\n");
  for (const auto& p : *ports) fmt::print("{}\n", p.describe());
  return kExitOk;
}

Result<BenchWiring> wire(std::string_view command, const BenchSource& bench, int& code) {
  auto wiring = wireBench(bench.config, benchOrigin(bench.fileName));
  if (!wiring) code = reportError(command, wiring.error());
  return wiring;
}

Result<BenchWiring> wire(std::string_view command, const BenchArgs& args, int& code) {
  auto bench = loadBenchSource(args.common.benchPath);
  if (!bench) {
    code = reportError(command, bench.error());
    return tl::unexpected(bench.error());
  }
  return wire(command, *bench, code);
}

// Status bit fields in words (the ICDs in docs/protocols.md): "0x05 (enabled, in position)".
// Bits the ICD does not define are named by number, so nothing is hidden.
struct BitName {
  unsigned bit;
  std::string_view name;
};

std::string statusWords(unsigned bits, std::initializer_list<BitName> names, std::string_view none) {
  std::string words;
  unsigned known = 0;
  for (const auto& n : names) {
    known |= 1u << n.bit;
    if ((bits & (1u << n.bit)) == 0) continue;
    words += (words.empty() ? "" : ", ") + std::string(n.name);
  }
  for (unsigned bit = 0; bit < 16; ++bit) {
    if ((bits & ~known & (1u << bit)) != 0)
      words += fmt::format("{}undefined bit {}", words.empty() ? "" : ", ", bit);
  }
  return fmt::format("{:#04x} ({})", bits, words.empty() ? std::string(none) : words);
}

std::string turntableStatusWords(const devices::AxisStatus& st) {
  const std::string words = statusWords(static_cast<unsigned>(st.bits()),
                                        {{0, "enabled"},
                                         {1, "moving"},
                                         {2, "in position"},
                                         {3, "FAULT"},
                                         {4, "at a limit"},
                                         {5, "EMERGENCY STOP"}},
                                        "servo off");
  std::string out = words;
  if (!st.enabled && st.bits() != 0) out.insert(out.find('(') + 1, "servo off, ");
  return out;
}

std::string starSimulatorStatusWords(const devices::StarSimulatorStatus& st) {
  return statusWords(static_cast<unsigned>(st.bits()),
                     {{0, "lamp on"}, {1, "output stable"}, {2, "LAMP FAILURE"}, {3, "OVER TEMPERATURE"}},
                     "lamp off");
}

std::string sensorStatusWords(std::uint16_t status) {
  return statusWords(
      status, {{0, "DETECTOR OVER TEMPERATURE"}, {1, "stray light"}, {2, "star list truncated"}}, "ok");
}

// Reads up to `count` star lists; returns how many had exactly one star, and describes the rest.
struct FrameCheck {
  int lists = 0;
  int single = 0;
  int none = 0;
  int multiple = 0;
  int flagged = 0;
  double lastX = 0.0;
  double lastY = 0.0;
  std::uint32_t lastGrey = 0;
  std::uint16_t status = 0;  // every list's status bits, or-ed
};

Result<FrameCheck> readFrames(devices::StarSensorLink& sensor, int count, devices::Nanos timeout) {
  FrameCheck c;
  int frames = 0;
  while (c.lists < count && frames < count * 4) {
    auto f = sensor.next(timeout);
    if (!f) return tl::unexpected(f.error());
    ++frames;
    const auto* list = std::get_if<devices::StarList>(&f->frame);
    if (!list) continue;
    ++c.lists;
    c.status = static_cast<std::uint16_t>(c.status | list->status);
    if (list->stars.empty()) {
      ++c.none;
    } else if (list->stars.size() > 1) {
      ++c.multiple;
    } else {
      ++c.single;
      if (list->stars[0].flags != 0) ++c.flagged;
      c.lastX = list->stars[0].xPx;
      c.lastY = list->stars[0].yPx;
      c.lastGrey = list->stars[0].greySum;
    }
  }
  return c;
}

int checkBench(const BenchArgs& args) {
  int code = kExitOk;
  auto wiring = wire("check", args, code);
  if (!wiring) return code;
  for (const auto& line : wiring->description()) fmt::print("{}\n", line);
  auto in = wiring->instruments();
  bool ok = true;
  if (auto s = in.turntable.connect(); !s) {
    fmt::print("turntable: NOT OK: {}\n", s.error().message);
    ok = false;
  } else if (auto idn = in.turntable.identify()) {
    fmt::print("turntable: {}\n", *idn);
    for (auto axis : {devices::Axis::Outer, devices::Axis::Inner}) {
      auto pos = in.turntable.position(axis);
      auto st = in.turntable.status(axis);
      if (pos && st) {
        fmt::print("  {} at {:.5f} deg, status {}\n", devices::axisName(axis), *pos,
                   turntableStatusWords(*st));
        if (st->fault || st->emergencyStop) ok = false;
      }
    }
  }
  bool lampWasOn = false;
  if (auto s = in.starSimulator.connect(); !s) {
    fmt::print("star simulator: NOT OK: {}\n", s.error().message);
    ok = false;
  } else {
    if (auto idn = in.starSimulator.identify()) fmt::print("star simulator: {}\n", *idn);
    if (auto st = in.starSimulator.state()) {
      lampWasOn = st->status.lampOn;
      fmt::print("  magnitude {:.2f}, band {}-{} nm, status {}\n", st->magnitude, st->band.loNm,
                 st->band.hiNm, starSimulatorStatusWords(st->status));
      if (st->status.lampFailure || st->status.overTemperature) ok = false;
    }
    if (!lampWasOn) {
      if (auto lit = in.starSimulator.setLamp(true); !lit) {
        fmt::print("star simulator: lamp will not light: {}\n", lit.error().message);
        ok = false;
      }
    }
    if (auto w = in.starSimulator.waitStable(devices::Nanos{6s}); !w) {
      fmt::print("star simulator: output not stable: {}\n", w.error().message);
      ok = false;
    }
  }
  if (auto s = in.sensor.open(); !s) {
    fmt::print("sensor: NOT OK: {}\n", s.error().message);
    ok = false;
  } else {
    in.sensor.discardPending();
    auto frames = readFrames(in.sensor, 5, devices::Nanos{2s});
    if (!frames) {
      fmt::print("sensor: no frames: {}\n", frames.error().message);
      ok = false;
    } else {
      fmt::print("sensor: {} star lists: {} with one star, {} empty, {} with several stars, {} flagged\n",
                 frames->lists, frames->single, frames->none, frames->multiple, frames->flagged);
      fmt::print("  status {}\n", sensorStatusWords(frames->status));
      if ((frames->status & devices::sensor_status::kOverTemperature) != 0) ok = false;
      if (frames->single > 0) {
        fmt::print("  star at ({:.3f}, {:.3f}) px, grey sum {}\n", frames->lastX, frames->lastY,
                   frames->lastGrey);
      }
      if (frames->none == frames->lists) {
        fmt::print(
            "  the star is not visible: lamp off, star outside the field, or the band misses the sensor's\n");
        ok = false;
      } else if (frames->multiple > 0) {
        fmt::print("  more than one star: stray light or a ghost in the collimator\n");
        ok = false;
      }
    }
    in.sensor.close();
  }
  if (!lampWasOn) (void)in.starSimulator.setLamp(false);
  in.starSimulator.disconnect();
  in.turntable.disconnect();
  fmt::print("{}\n", ok ? "check: OK" : "check: NOT OK");
  return ok ? kExitOk : kExitFailed;
}

// After a failed move: where each axis is going now (the driver stopped any it did not mean to move).
void printTargets(devices::Turntable& turntable) {
  for (auto axis : {devices::Axis::Outer, devices::Axis::Inner}) {
    if (auto t = turntable.target(axis)) {
      fmt::print(stderr, "starbench move: {} axis going to {:.5f} deg\n", devices::axisName(axis), *t);
    } else {
      fmt::print(stderr, "starbench move: {} axis: target unknown: {}\n", devices::axisName(axis),
                 t.error().message);
    }
  }
}

int moveAxis(const BenchArgs& args) {
  std::optional<devices::Axis> axis;
  if (args.axis == "outer" || args.axis == "1") axis = devices::Axis::Outer;
  if (args.axis == "inner" || args.axis == "2") axis = devices::Axis::Inner;
  if (!axis) {
    fmt::print(stderr, "starbench move: AXIS must be outer, inner, 1 or 2; got '{}'\n", args.axis);
    return kExitUsage;
  }
  const auto angleDeg = parseDecimalDeg(args.angle);
  if (!angleDeg) {
    fmt::print(stderr, "starbench move: DEG must be a finite decimal angle such as 0.5 or -12.25; got '{}'\n",
               args.angle.substr(0, 40));
    return kExitUsage;
  }
  auto bench = loadBenchSource(args.common.benchPath);
  if (!bench) return reportError("move", bench.error());
  // Before anything is wired or connected: connecting enables the axes.
  if (auto s =
          acq::checkMotionTarget(bench->config.turntable, *axis, *angleDeg, benchOrigin(bench->fileName));
      !s) {
    return reportError("move", s.error());
  }
  int code = kExitOk;
  auto wiring = wire("move", *bench, code);
  if (!wiring) return code;
  auto in = wiring->instruments();
  if (auto s = in.turntable.connect(); !s) return reportError("move", Error{Errc::Io, s.error().message});
  const std::optional<double> outer = axis == devices::Axis::Outer ? angleDeg : std::nullopt;
  const std::optional<double> inner = axis == devices::Axis::Inner ? angleDeg : std::nullopt;
  auto report = in.turntable.move(outer, inner);
  if (!report) {
    fmt::print(stderr, "starbench move: {}\n", report.error().message);
    if (report.error().code != Errc::Config) printTargets(in.turntable);
    in.turntable.disconnect();
    const bool refused = report.error().code == Errc::DeviceRefused || report.error().code == Errc::Config;
    return refused ? kExitUsage : kExitFailed;
  }
  for (const auto& r : {report->outer, report->inner}) {
    if (r) {
      fmt::print("{}: target {:.5f} deg, encoder {:.5f} deg, settled in {:.3f} s\n",
                 devices::axisName(r->axis), r->targetDeg, r->encoderDeg,
                 std::chrono::duration<double>(report->settleTime()).count());
    }
  }
  in.turntable.disconnect();
  return kExitOk;
}

int monitorSensor(const BenchArgs& args) {
  auto bench = loadBenchSource(args.common.benchPath);
  if (!bench) return reportError("monitor", bench.error());
  int code = kExitOk;
  auto wiring = wire("monitor", *bench, code);
  if (!wiring) return code;
  auto in = wiring->instruments();
  // On simulated time the sensor delivers frames as fast as they can be computed: one line per
  // frame at the sensor's real rate needs the simulated time line held to the wall clock.
  devices::SteadyClock wall;
  std::optional<devices::RealTimePacer> pacer;
  if (bench->config.clock == acq::ClockKind::Simulated) pacer.emplace(in.clock, wall);
  const auto& stop = installStopHandlers();
  // A simulated sensor shows a star only with the lamp lit.
  if (in.starSimulator.connect()) (void)in.starSimulator.setLamp(true);
  if (auto s = in.sensor.open(); !s) return reportError("monitor", Error{Errc::Io, s.error().message});
  std::optional<devices::Nanos> firstArrival;
  int lists = 0;
  for (int i = 0; (args.follow || lists < args.frames) && !stop.load(); ++i) {
    auto f = in.sensor.next(devices::Nanos{2s});
    if (pacer) pacer->pace();
    if (!f) {
      fmt::print("sensor: {}\n", f.error().message);
      if (f.error().code != Errc::Timeout) return kExitFailed;
      continue;
    }
    const auto* list = std::get_if<devices::StarList>(&f->frame);
    if (!list) continue;
    ++lists;
    // The rate between star lists, from the first one seen (the link's start-up is not a frame period).
    if (!firstArrival) firstArrival = f->arrivedAt;
    const double elapsedS = std::chrono::duration<double>(f->arrivedAt - *firstArrival).count();
    const double rateHz = elapsedS > 0 ? (lists - 1) / elapsedS : 0.0;
    const auto counters = in.sensor.counters();
    if (list->stars.empty()) {
      fmt::print(
          "frame {:>8}  no star                                  {:6.2f} Hz  crc {} resync {} reconnect {}\n",
          list->frameCounter, rateHz, counters.crcErrors, counters.resyncs, counters.reconnects);
    } else {
      const auto& s = list->stars[0];
      fmt::print(
          "frame {:>8}  x {:9.4f}  y {:9.4f}  grey {:>6}  stars {}  {:6.2f} Hz  crc {} resync {} reconnect "
          "{}\n",
          list->frameCounter, s.xPx, s.yPx, s.greySum, list->stars.size(), rateHz, counters.crcErrors,
          counters.resyncs, counters.reconnects);
    }
    std::fflush(stdout);
  }
  in.sensor.close();
  return kExitOk;
}

}  // namespace

void registerBenchCommands(CLI::App& app, CommandRegistry& registry) {
  auto* ports = app.add_subcommand("ports", "list serial ports with USB ids and serial numbers");
  auto portsArgs = std::make_shared<BenchArgs>();
  addDbOption(*ports, portsArgs->common);
  ports->callback([&registry] { registry.select([] { return listPorts(); }); });

  auto checkArgs = std::make_shared<BenchArgs>();
  auto* check = app.add_subcommand("check", "identify every instrument and look at the star; moves nothing");
  addDbOption(*check, checkArgs->common);
  addBenchOption(*check, checkArgs->common);
  check->callback(
      [&registry, checkArgs] { registry.select([checkArgs] { return checkBench(*checkArgs); }); });

  auto moveArgs = std::make_shared<BenchArgs>();
  auto* move = app.add_subcommand("move", "move one turntable axis to an absolute angle");
  move->add_option("AXIS", moveArgs->axis, "outer | inner | 1 | 2")->required();
  move->add_option("DEG", moveArgs->angle, "target angle (deg, plain decimal)")->required();
  addDbOption(*move, moveArgs->common);
  addBenchOption(*move, moveArgs->common);
  move->callback([&registry, moveArgs] { registry.select([moveArgs] { return moveAxis(*moveArgs); }); });

  auto monitorArgs = std::make_shared<BenchArgs>();
  auto* monitor = app.add_subcommand("monitor", "live centroid, grey sum, frame rate and link counters");
  addDbOption(*monitor, monitorArgs->common);
  addBenchOption(*monitor, monitorArgs->common);
  auto* frames = monitor->add_option("--frames", monitorArgs->frames, "star lists to show (a positive count)")
                     ->check(CLI::Range(1, std::numeric_limits<int>::max()))
                     ->capture_default_str();
  monitor->add_flag("--follow", monitorArgs->follow, "show star lists until Ctrl-C")->excludes(frames);
  monitor->callback(
      [&registry, monitorArgs] { registry.select([monitorArgs] { return monitorSensor(*monitorArgs); }); });
}

}  // namespace sb::app
