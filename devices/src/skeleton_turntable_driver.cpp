// TEMPLATE (see the header): a driver is its codec on a transport, with a timeout on every exchange.

#include "devices/skeleton_turntable_driver.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace sb::devices {

namespace skeleton {

std::string helloCommand() {
  return "HELLO\n";
}
std::string gotoCommand(Axis axis, double deg) {
  return fmt::format("GOTO {} {:.5f}\n", axisNumber(axis), deg);
}
std::string whereCommand(Axis axis) {
  return fmt::format("WHERE {}\n", axisNumber(axis));
}
std::string haltCommand() {
  return "HALT\n";
}
std::string clearCommand(Axis axis) {
  return fmt::format("CLEAR {}\n", axisNumber(axis));
}

Result<std::string> parseReply(std::string_view line) {
  if (line == "OK") return std::string();
  if (line.rfind("OK ", 0) == 0) return std::string(line.substr(3));
  if (line.rfind("NO ", 0) == 0) {
    return fail(Errc::DeviceRefused, "skeleton turntable: refused: " + std::string(line.substr(3)));
  }
  return fail(Errc::Protocol, "skeleton turntable: not a reply: '" + std::string(line) + "'");
}

Result<AxisReading> parseWhere(std::string_view payload) {
  std::istringstream in{std::string(payload)};
  AxisReading r;
  int bits = -1;
  std::string rest;
  if (!(in >> r.positionDeg >> r.targetDeg >> bits) || bits < 0 || bits > 63 || (in >> rest)) {
    return fail(Errc::Protocol, "skeleton turntable: WHERE reply is not '<pos> <target> <bits>': '" +
                                    std::string(payload) + "'");
  }
  r.status = AxisStatus::fromBits(bits);
  return r;
}

}  // namespace skeleton

SkeletonTurntableDriver::SkeletonTurntableDriver(std::unique_ptr<ByteTransport> transport, Clock& clock,
                                                 SkeletonTurntableOptions options)
    : transport_(std::move(transport)), clock_(clock), options_(options) {}

Result<std::string> SkeletonTurntableDriver::ask(const std::string& command) {
  // Strict request/response: nothing pending can be the reply to the command about to go.
  transport_->discardInput();
  received_.clear();
  const auto bytes = std::span(reinterpret_cast<const std::uint8_t*>(command.data()), command.size());
  if (auto ok = transport_->writeAll(bytes, options_.replyTimeout); !ok) return tl::unexpected(ok.error());
  const std::string shown = command.substr(0, command.size() - 1);
  const Nanos deadline = clock_.now() + Nanos(options_.replyTimeout);
  std::array<std::uint8_t, 256> buffer{};
  for (;;) {
    if (const auto lf = received_.find('\n'); lf != std::string::npos) {
      std::string line = received_.substr(0, lf);
      received_.erase(0, lf + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return skeleton::parseReply(line);
    }
    const Nanos left = deadline - clock_.now();
    if (left <= Nanos{0}) {
      return fail(Errc::Timeout, fmt::format("skeleton turntable: no reply to '{}' within {} ms", shown,
                                             options_.replyTimeout.count()));
    }
    auto n = transport_->read(buffer, left);
    if (n) {
      received_.append(reinterpret_cast<const char*>(buffer.data()), *n);
    } else if (n.error().code != Errc::Timeout) {
      return tl::unexpected(n.error());
    }
  }
}

Status SkeletonTurntableDriver::connect() {
  if (auto ok = transport_->open(); !ok) return ok;
  auto hello = ask(skeleton::helloCommand());
  if (!hello) {
    transport_->close();
    return tl::unexpected(hello.error());
  }
  identity_ = *hello;
  return {};
}

void SkeletonTurntableDriver::disconnect() {
  transport_->close();
}

Result<std::string> SkeletonTurntableDriver::identify() {
  if (identity_.empty()) return fail(Errc::Disconnected, "skeleton turntable: not connected");
  return identity_;
}

Result<skeleton::AxisReading> SkeletonTurntableDriver::where(Axis axis) {
  auto payload = ask(skeleton::whereCommand(axis));
  if (!payload) return tl::unexpected(payload.error());
  return skeleton::parseWhere(*payload);
}

Result<AxisMoveReport> SkeletonTurntableDriver::awaitArrival(Axis axis, double targetDeg, Nanos deadline) {
  for (;;) {
    auto r = where(axis);
    if (!r) return tl::unexpected(r.error());
    if (r->status.fault || r->status.emergencyStop) {
      return fail(Errc::DeviceFault, fmt::format("skeleton turntable: {} axis in fault (bits {})",
                                                 axisName(axis), r->status.bits()));
    }
    if (r->status.inPosition && !r->status.moving &&
        std::abs(r->positionDeg - targetDeg) <= options_.windowDeg) {
      return AxisMoveReport{axis, targetDeg, r->positionDeg};
    }
    if (clock_.now() >= deadline) {
      return fail(Errc::Timeout, fmt::format("skeleton turntable: {} axis not at {:.5f} within {} ms",
                                             axisName(axis), targetDeg, options_.moveTimeout.count()));
    }
    clock_.sleepFor(options_.pollInterval);
  }
}

Result<MoveReport> SkeletonTurntableDriver::move(std::optional<double> outerDeg,
                                                 std::optional<double> innerDeg) {
  MoveReport report;
  const std::array<std::pair<Axis, std::optional<double>>, 2> commanded{
      {{Axis::Outer, outerDeg}, {Axis::Inner, innerDeg}}};
  // Whatever fails after the first GOTO leaves nothing moving that the caller did not ask for.
  const auto halted = [this](const Error& e) {
    const auto halt = stop();
    return Error{e.code, e.message + (halt ? "; halted both axes (HALT)" : "; HALT failed too"),
                 e.deviceCode};
  };
  bool anyCommanded = false;
  for (const auto& [axis, deg] : commanded) {
    if (!deg) continue;
    if (auto ok = ask(skeleton::gotoCommand(axis, *deg)); !ok) {
      return tl::unexpected(anyCommanded ? halted(ok.error()) : ok.error());
    }
    if (!anyCommanded) report.commandedAt = clock_.now();
    anyCommanded = true;
  }
  const Nanos deadline = clock_.now() + Nanos(options_.moveTimeout);
  for (const auto& [axis, deg] : commanded) {
    if (!deg) continue;
    auto arrived = awaitArrival(axis, *deg, deadline);
    if (!arrived) return tl::unexpected(halted(arrived.error()));
    (axis == Axis::Outer ? report.outer : report.inner) = *arrived;
  }
  report.settledAt = clock_.now();
  return report;
}

Result<double> SkeletonTurntableDriver::position(Axis axis) {
  auto r = where(axis);
  if (!r) return tl::unexpected(r.error());
  return r->positionDeg;
}

Result<double> SkeletonTurntableDriver::target(Axis axis) {
  auto r = where(axis);
  if (!r) return tl::unexpected(r.error());
  return r->targetDeg;
}

Result<AxisStatus> SkeletonTurntableDriver::status(Axis axis) {
  auto r = where(axis);
  if (!r) return tl::unexpected(r.error());
  return r->status;
}

Result<AxisLimits> SkeletonTurntableDriver::limits(Axis) {
  return fail(Errc::DeviceRefused, "skeleton turntable: the dialect has no limits query");
}

Result<MotionProfile> SkeletonTurntableDriver::profile(Axis) {
  return fail(Errc::DeviceRefused, "skeleton turntable: the dialect has no motion profile");
}

Status SkeletonTurntableDriver::setProfile(Axis, const MotionProfile&) {
  return fail(Errc::DeviceRefused, "skeleton turntable: the dialect has no motion profile");
}

Status SkeletonTurntableDriver::stop() {
  auto ok = ask(skeleton::haltCommand());
  if (!ok) return tl::unexpected(ok.error());
  return {};
}

Status SkeletonTurntableDriver::clearFault(Axis axis) {
  auto ok = ask(skeleton::clearCommand(axis));
  if (!ok) return tl::unexpected(ok.error());
  return {};
}

std::unique_ptr<Turntable> makeSkeletonTurntable(std::unique_ptr<ByteTransport> transport, Clock& clock,
                                                 const DriverSettings& settings) {
  SkeletonTurntableOptions options;
  options.replyTimeout = settings.replyTimeout;
  return std::make_unique<SkeletonTurntableDriver>(std::move(transport), clock, options);
}

}  // namespace sb::devices
