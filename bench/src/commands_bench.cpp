// `starbench ports`, `check`, `move AXIS DEG`, `monitor`: the bench by hand, through the same
// wiring and drivers a campaign uses.

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include <fmt/core.h>

#include "commands.h"
#include "devices/serial_ports.h"
#include "signals.h"
#include "wiring.h"

namespace sb::app {
namespace {

using namespace std::chrono_literals;

struct BenchArgs {
  CommonArgs common;
  std::string axis;
  double angleDeg = 0.0;
  int frames = 20;
};

int listPorts() {
  auto lister = devices::makeSystemPortLister();
  auto ports = lister->list();
  if (!ports) return reportError("ports", ports.error());
  if (ports->empty()) fmt::print("no serial ports found\n");
  for (const auto& p : *ports) fmt::print("{}\n", p.describe());
  return kExitOk;
}

Result<BenchWiring> wire(std::string_view command, const BenchArgs& args, int& code) {
  auto bench = loadBenchSource(args.common.benchPath);
  if (!bench) {
    code = reportError(command, bench.error());
    return tl::unexpected(bench.error());
  }
  auto wiring = wireBench(bench->config);
  if (!wiring) code = reportError(command, wiring.error());
  return wiring;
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
        fmt::print("  {} at {:.5f} deg, status {:#04x}{}\n", devices::axisName(axis), *pos, st->bits(),
                   st->fault ? " (FAULT)" : "");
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
      fmt::print("  magnitude {:.2f}, band {}-{} nm, lamp {}\n", st->magnitude, st->band.loNm, st->band.hiNm,
                 lampWasOn ? "on" : "off");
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
      if (frames->single > 0) {
        fmt::print("  star at ({:.3f}, {:.3f}) px, grey sum {}\n", frames->lastX, frames->lastY, frames->lastGrey);
      }
      if (frames->none == frames->lists) {
        fmt::print("  the star is not visible: lamp off, star outside the field, or the band misses the sensor's\n");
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

int moveAxis(const BenchArgs& args) {
  std::optional<double> outer;
  std::optional<double> inner;
  if (args.axis == "outer" || args.axis == "1") {
    outer = args.angleDeg;
  } else if (args.axis == "inner" || args.axis == "2") {
    inner = args.angleDeg;
  } else {
    fmt::print(stderr, "starbench move: AXIS must be outer, inner, 1 or 2; got '{}'\n", args.axis);
    return kExitUsage;
  }
  if (!std::isfinite(args.angleDeg)) {
    fmt::print(stderr, "starbench move: DEG must be a finite angle\n");
    return kExitUsage;
  }
  int code = kExitOk;
  auto wiring = wire("move", args, code);
  if (!wiring) return code;
  auto in = wiring->instruments();
  if (auto s = in.turntable.connect(); !s) return reportError("move", Error{Errc::Io, s.error().message});
  auto report = in.turntable.move(outer, inner);
  if (!report) {
    fmt::print(stderr, "starbench move: {}\n", report.error().message);
    return report.error().code == Errc::DeviceRefused ? kExitUsage : kExitFailed;
  }
  for (const auto& r : {report->outer, report->inner}) {
    if (r) {
      fmt::print("{}: target {:.5f} deg, encoder {:.5f} deg, settled in {:.3f} s\n", devices::axisName(r->axis),
                 r->targetDeg, r->encoderDeg, std::chrono::duration<double>(report->settleTime()).count());
    }
  }
  in.turntable.disconnect();
  return kExitOk;
}

int monitorSensor(const BenchArgs& args) {
  int code = kExitOk;
  auto wiring = wire("monitor", args, code);
  if (!wiring) return code;
  auto in = wiring->instruments();
  const auto& stop = installStopHandlers();
  // A simulated sensor shows a star only with the lamp lit.
  if (in.starSimulator.connect()) (void)in.starSimulator.setLamp(true);
  if (auto s = in.sensor.open(); !s) return reportError("monitor", Error{Errc::Io, s.error().message});
  std::optional<devices::Nanos> firstArrival;
  int lists = 0;
  for (int i = 0; (args.frames <= 0 || lists < args.frames) && !stop.load(); ++i) {
    auto f = in.sensor.next(devices::Nanos{2s});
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
      fmt::print("frame {:>8}  no star                                  {:6.2f} Hz  crc {} resync {} reconnect {}\n",
                 list->frameCounter, rateHz, counters.crcErrors, counters.resyncs, counters.reconnects);
    } else {
      const auto& s = list->stars[0];
      fmt::print("frame {:>8}  x {:9.4f}  y {:9.4f}  grey {:>6}  stars {}  {:6.2f} Hz  crc {} resync {} reconnect {}\n",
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
  check->callback([&registry, checkArgs] { registry.select([checkArgs] { return checkBench(*checkArgs); }); });

  auto moveArgs = std::make_shared<BenchArgs>();
  auto* move = app.add_subcommand("move", "move one turntable axis to an absolute angle");
  move->add_option("AXIS", moveArgs->axis, "outer | inner | 1 | 2")->required();
  move->add_option("DEG", moveArgs->angleDeg, "target angle (deg)")->required();
  addDbOption(*move, moveArgs->common);
  addBenchOption(*move, moveArgs->common);
  move->callback([&registry, moveArgs] { registry.select([moveArgs] { return moveAxis(*moveArgs); }); });

  auto monitorArgs = std::make_shared<BenchArgs>();
  auto* monitor = app.add_subcommand("monitor", "live centroid, grey sum, frame rate and link counters");
  addDbOption(*monitor, monitorArgs->common);
  addBenchOption(*monitor, monitorArgs->common);
  monitor->add_option("--frames", monitorArgs->frames, "star lists to show (0: until Ctrl-C)")->capture_default_str();
  monitor->callback([&registry, monitorArgs] { registry.select([monitorArgs] { return monitorSensor(*monitorArgs); }); });
}

}  // namespace sb::app
