#include "devices/turntable_driver.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <stdexcept>
#include <utility>

#include "devices/turntable_codec.h"
#include "devices/turntable_icd.h"

namespace sb::devices {
namespace tp = turntable_codec;
namespace icd = turntable_icd;

namespace {

std::string axisTag(Axis axis) {
  return std::string(axisName(axis)) + " axis";
}

Result<std::string> lineOf(const tp::Command& command) {
  auto line = tp::formatCommand(command);
  if (!line) return line;
  std::string text = std::move(*line);
  if (!text.empty() && text.back() == '\n') text.pop_back();
  return text;
}

std::string fmtDeg(double deg) {
  return ascii::formatFixed(deg, tp::kPositionDecimalsReply);
}

}  // namespace

Status TurntableDriverOptions::validate() const {
  if (replyTimeout.count() <= 0 || resetTimeout.count() <= 0) {
    return fail(Errc::InvalidArgument, "turntable driver: replyTimeout and resetTimeout must be > 0");
  }
  if (pollInterval.count() <= 0)
    return fail(Errc::InvalidArgument, "turntable driver: pollInterval must be > 0");
  if (!(moveTimeoutFactor >= 1.0) || !std::isfinite(moveTimeoutFactor)) {
    return fail(Errc::InvalidArgument, "turntable driver: moveTimeoutFactor must be >= 1");
  }
  if (moveTimeoutMargin.count() < 0)
    return fail(Errc::InvalidArgument, "turntable driver: moveTimeoutMargin < 0");
  if (encoderRechecks < 0) return fail(Errc::InvalidArgument, "turntable driver: encoderRechecks < 0");
  return {};
}

namespace {
AsciiExchangeOptions exchangeOptions(const TurntableDriverOptions& o) {
  if (auto v = o.validate(); !v) throw std::invalid_argument(v.error().message);
  AsciiExchangeOptions e;
  e.device = std::string(tp::kDialect.device);
  e.handshake = AsciiHandshake::scpi();
  e.replyTimeout = o.replyTimeout;
  e.resyncWait = o.resyncWait;
  e.queryRetries = o.queryRetries;
  e.reconnectTimeout = o.reconnectTimeout;
  return e;
}
}  // namespace

TurntableDriver::TurntableDriver(std::unique_ptr<ByteTransport> transport, Clock& clock,
                                 TurntableDriverOptions options)
    : exchange_(std::move(transport), clock, exchangeOptions(options)),
      clock_(clock),
      options_(std::move(options)) {
  // A controller that lost power or a re-plugged adapter comes back with its axes disabled.
  exchange_.setReconnectHook([this] { return enableBoth(); });
}

Status TurntableDriver::setting(const std::string& line, Axis axis, bool hasAxis,
                                std::chrono::milliseconds timeout) {
  AsciiRequest request{line, false, timeout, hasAxis ? axisTag(axis) : std::string()};
  return exchange_.transact<void>(
      request, [&](std::string_view reply) { return ascii::parseOkReply(tp::kDialect, reply, line); });
}

Status TurntableDriver::enableBoth() {
  for (Axis axis : {Axis::Outer, Axis::Inner}) {
    auto line = lineOf(tp::Command::enable(axis, true));
    if (auto s = setting(*line, axis, true); !s) return s;
  }
  return {};
}

Status TurntableDriver::readAxisSetup(Axis axis) {
  auto l = limits(axis);
  if (!l) return tl::unexpected(l.error());
  limits_[index(axis)] = *l;
  auto p = profile(axis);
  if (!p) return tl::unexpected(p.error());
  return {};
}

Status TurntableDriver::connect() {
  if (auto id = exchange_.connect(); !id) return tl::unexpected(id.error());
  auto fail_ = [&](Status s) {
    exchange_.disconnect();
    return s;
  };
  if (options_.profile) {
    for (Axis axis : {Axis::Outer, Axis::Inner}) {
      if (auto s = setProfile(axis, *options_.profile); !s) return fail_(s);
    }
  }
  if (auto s = enableBoth(); !s) return fail_(s);
  for (Axis axis : {Axis::Outer, Axis::Inner}) {
    if (auto s = readAxisSetup(axis); !s) return fail_(s);
  }
  return {};
}

void TurntableDriver::disconnect() {
  exchange_.disconnect();
}

Result<std::string> TurntableDriver::identify() {
  if (!exchange_.connected()) return fail(Errc::Disconnected, "turntable: not connected (identify)");
  return exchange_.identity();
}

Result<double> TurntableDriver::position(Axis axis) {
  const auto line = tp::describe(tp::Command::forAxis(tp::CommandKind::QueryPosition, axis));
  return exchange_.transact<double>(AsciiRequest{line, true, {}, axisTag(axis)},
                                    [&](std::string_view r) { return tp::parsePositionReply(r, line); });
}

Result<double> TurntableDriver::target(Axis axis) {
  const auto line = tp::describe(tp::Command::forAxis(tp::CommandKind::QueryTarget, axis));
  return exchange_.transact<double>(AsciiRequest{line, true, {}, axisTag(axis)},
                                    [&](std::string_view r) { return tp::parsePositionReply(r, line); });
}

Result<AxisStatus> TurntableDriver::axisStatus(Axis axis) {
  const auto line = tp::describe(tp::Command::forAxis(tp::CommandKind::QueryStatus, axis));
  return exchange_.transact<AxisStatus>(AsciiRequest{line, true, {}, axisTag(axis)},
                                        [&](std::string_view r) { return tp::parseStatusReply(r, line); });
}

Result<AxisStatus> TurntableDriver::status(Axis axis) {
  return axisStatus(axis);
}

Result<AxisLimits> TurntableDriver::limits(Axis axis) {
  const auto line = tp::describe(tp::Command::forAxis(tp::CommandKind::QueryLimits, axis));
  auto l = exchange_.transact<AxisLimits>(AsciiRequest{line, true, {}, axisTag(axis)},
                                          [&](std::string_view r) { return tp::parseLimitsReply(r, line); });
  if (l) limits_[index(axis)] = *l;
  return l;
}

Result<MotionProfile> TurntableDriver::profile(Axis axis) {
  const std::string tag = axisTag(axis);
  MotionProfile p;
  const auto rate = tp::describe(tp::Command::forAxis(tp::CommandKind::QueryRate, axis));
  auto r = exchange_.transact<double>(AsciiRequest{rate, true, {}, tag},
                                      [&](std::string_view s) { return tp::parseRateReply(s, rate); });
  if (!r) return tl::unexpected(r.error());
  p.rateDegPerS = *r;
  const auto acc = tp::describe(tp::Command::forAxis(tp::CommandKind::QueryAccel, axis));
  auto a = exchange_.transact<double>(AsciiRequest{acc, true, {}, tag},
                                      [&](std::string_view s) { return tp::parseRateReply(s, acc); });
  if (!a) return tl::unexpected(a.error());
  p.accelDegPerS2 = *a;
  const auto win = tp::describe(tp::Command::forAxis(tp::CommandKind::QueryWindow, axis));
  auto w = exchange_.transact<double>(AsciiRequest{win, true, {}, tag},
                                      [&](std::string_view s) { return tp::parseWindowReply(s, win); });
  if (!w) return tl::unexpected(w.error());
  p.windowDeg = *w;
  const auto dwell = tp::describe(tp::Command::forAxis(tp::CommandKind::QueryDwell, axis));
  auto d = exchange_.transact<int>(AsciiRequest{dwell, true, {}, tag},
                                   [&](std::string_view s) { return tp::parseDwellReply(s, dwell); });
  if (!d) return tl::unexpected(d.error());
  p.dwell = std::chrono::milliseconds(*d);
  profiles_[index(axis)] = p;
  return p;
}

Status TurntableDriver::setProfile(Axis axis, const MotionProfile& p) {
  if (!std::isfinite(p.rateDegPerS) || !std::isfinite(p.accelDegPerS2) || !std::isfinite(p.windowDeg)) {
    return fail(Errc::InvalidArgument, "turntable: profile of the " + axisTag(axis) + " is not finite");
  }
  if (p.dwell.count() < 0 || p.dwell.count() > icd::kMaxDwellMs) {
    return fail(Errc::InvalidArgument, "turntable: dwell " + std::to_string(p.dwell.count()) + " ms of the " +
                                           axisTag(axis) + " is outside 0 .. " +
                                           std::to_string(icd::kMaxDwellMs) + " ms");
  }
  const tp::Command commands[] = {tp::Command::setRate(axis, p.rateDegPerS),
                                  tp::Command::setAccel(axis, p.accelDegPerS2),
                                  tp::Command::setWindow(axis, p.windowDeg),
                                  tp::Command::setDwell(axis, static_cast<int>(p.dwell.count()))};
  for (const auto& command : commands) {
    auto line = lineOf(command);
    if (!line) return tl::unexpected(line.error());
    if (auto s = setting(*line, axis, true); !s) return s;
  }
  // What the controller keeps may be rounded: read it back rather than assume.
  auto back = profile(axis);
  if (!back) return tl::unexpected(back.error());
  return {};
}

Status TurntableDriver::stop() {
  return setting(tp::describe(tp::Command::stopAll()), Axis::Outer, false);
}

Status TurntableDriver::clearFault(Axis axis) {
  return setting(tp::describe(tp::Command::forAxis(tp::CommandKind::ClearFault, axis)), axis, true);
}

Status TurntableDriver::reset() {
  if (auto s = setting(tp::describe(tp::Command::reset()), Axis::Outer, false, options_.resetTimeout); !s) {
    return s;
  }
  for (Axis axis : {Axis::Outer, Axis::Inner}) {
    if (auto s = readAxisSetup(axis); !s) return s;
  }
  return {};
}

Nanos TurntableDriver::moveTimeout(double distanceDeg, const MotionProfile& p) const {
  const double d = std::abs(distanceDeg);
  const double v = p.rateDegPerS > 0.0 ? p.rateDegPerS : 1e-3;
  const double a = p.accelDegPerS2 > 0.0 ? p.accelDegPerS2 : 1e-3;
  // Trapezoid when the rate is reached, triangle otherwise.
  const double motionS = d >= v * v / a ? d / v + v / a : 2.0 * std::sqrt(d / a);
  const double totalS =
      (motionS + std::chrono::duration<double>(p.dwell).count()) * options_.moveTimeoutFactor;
  return std::chrono::duration_cast<Nanos>(std::chrono::duration<double>(totalS)) +
         options_.moveTimeoutMargin;
}

Status TurntableDriver::checkStatus(Axis axis, const AxisStatus& s, double targetDeg) const {
  // The message is built only for a fault: a move polls the status every few milliseconds.
  const auto message = [&](std::string_view what) {
    std::string text = "turntable: ";
    text += axisTag(axis);
    text += " (AX";
    text += std::to_string(axisNumber(axis));
    text += ')';
    text += what;
    text += " while moving to ";
    text += fmtDeg(targetDeg);
    text += " (";
    text += tp::describe(tp::Command::forAxis(tp::CommandKind::QueryStatus, axis));
    text += " = ";
    text += std::to_string(s.bits());
    text += ')';
    return text;
  };
  const auto faultWith = [&](std::string_view what, int code) {
    std::string text = message(what);
    text += ": ";
    text += ascii::describeCode(tp::kDialect, code);
    return fail(Errc::DeviceFault, std::move(text), code);
  };
  if (s.emergencyStop) return faultWith(" emergency stop", icd::kEmergencyStop);
  if (s.fault) return faultWith(" in fault", icd::kAxisInFault);
  if (!s.enabled) return faultWith(" not enabled", icd::kAxisNotEnabled);
  if (s.atLimit && !s.moving) {
    // Bit 4 is also set standing at a limit that was the target itself; only a stop short of the
    // target at a limit is a failure.
    const AxisLimits& l = limits_[index(axis)];
    const double window = profiles_[index(axis)].windowDeg;
    const bool targetAtLimit =
        std::abs(targetDeg - l.minDeg) <= window || std::abs(targetDeg - l.maxDeg) <= window;
    if (!targetAtLimit) return fail(Errc::DeviceFault, message(" stopped at a software limit"));
  }
  return {};
}

Status TurntableDriver::commandTarget(Axis axis, double targetDeg, const std::string& line, bool& uncertain) {
  uncertain = false;
  auto s = setting(line, axis, true);
  if (s) return s;
  const Error& error = s.error();
  // An ERR reply changed nothing (ICD); anything else leaves open whether the controller took it.
  if (error.code == Errc::DeviceRefused || error.code == Errc::DeviceFault) return s;
  const std::string query = tp::describe(tp::Command::forAxis(tp::CommandKind::QueryTarget, axis));
  auto going = target(axis);
  if (!going) {
    uncertain = true;
    return fail(error.code, error.message + "; " + query + " unanswered as well (" + going.error().message +
                                "): where the " + axisTag(axis) + " is going is unknown");
  }
  // The controller keeps the target on its 0.00001 deg grid; the reply has one more decimal.
  if (std::abs(*going - targetDeg) <= 0.5 * icd::kResolutionDeg) {
    spdlog::warn("turntable: the reply to '{}' was lost ({}); {} reads {}: the move was taken", line,
                 error.message, query, fmtDeg(*going));
    return {};
  }
  return fail(error.code, error.message + "; " + query + " reads " + fmtDeg(*going) + ": the " +
                              axisTag(axis) + " did not take it");
}

Error TurntableDriver::abandonMove(Error error, const std::vector<Axis>& axes) {
  for (Axis axis : axes) {
    const std::string line = tp::describe(tp::Command::forAxis(tp::CommandKind::StopAxis, axis));
    if (auto s = setting(line, axis, true)) {
      error.message += "; stopped the " + axisTag(axis) + " (" + line + ")";
    } else {
      error.message += "; could not stop the " + axisTag(axis) + ": " + s.error().message;
    }
  }
  return error;
}

Result<MoveReport> TurntableDriver::move(std::optional<double> outerDeg, std::optional<double> innerDeg) {
  if (!outerDeg && !innerDeg)
    return fail(Errc::InvalidArgument, "turntable: move without any axis commanded");
  struct Pending {
    Axis axis;
    double targetDeg;
    bool done = false;
    int rechecks = 0;
    AxisMoveReport report;
  };
  std::vector<Pending> axes;
  if (outerDeg) axes.push_back({Axis::Outer, *outerDeg, false, 0, {}});
  if (innerDeg) axes.push_back({Axis::Inner, *innerDeg, false, 0, {}});
  std::vector<std::string> lines;
  for (const auto& p : axes) {
    auto line = lineOf(tp::Command::setPosition(p.axis, p.targetDeg));
    if (!line) {
      return fail(Errc::InvalidArgument, "turntable: target of the " + axisTag(p.axis) + " is not finite");
    }
    lines.push_back(std::move(*line));
  }
  // The distance sets the deadline; an unreadable position fails before anything moved.
  Nanos timeout{0};
  for (const auto& p : axes) {
    auto start = position(p.axis);
    if (!start) return tl::unexpected(start.error());
    timeout = std::max(timeout, moveTimeout(p.targetDeg - *start, profiles_[index(p.axis)]));
  }
  MoveReport report;
  std::vector<Axis> commanded;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    bool uncertain = false;
    if (auto s = commandTarget(axes[i].axis, axes[i].targetDeg, lines[i], uncertain); !s) {
      // Half a two-axis move is a move nobody asked for: the axis already under way is stopped,
      // and so is this one when the controller could not even say whether it took the target.
      if (uncertain) commanded.push_back(axes[i].axis);
      return tl::unexpected(abandonMove(s.error(), commanded));
    }
    commanded.push_back(axes[i].axis);
    if (i == 0) report.commandedAt = clock_.now();
  }
  // From here on every failure stops the axes of this move that are not in position yet.
  // An axis in fault has stopped by itself (ICD), and an emergency stop has stopped both.
  auto abandon = [&](Error error, std::optional<Axis> halted = std::nullopt, bool allHalted = false) {
    std::vector<Axis> moving;
    for (const auto& p : axes) {
      if (!p.done && !allHalted && p.axis != halted) moving.push_back(p.axis);
    }
    return tl::unexpected(abandonMove(std::move(error), moving));
  };
  const Nanos deadline = report.commandedAt + timeout;
  for (;;) {
    bool allDone = true;
    for (auto& p : axes) {
      if (p.done) continue;
      auto s = axisStatus(p.axis);
      if (!s) return abandon(s.error());
      if (auto c = checkStatus(p.axis, *s, p.targetDeg); !c) {
        return abandon(c.error(), s->fault ? std::optional<Axis>(p.axis) : std::nullopt, s->emergencyStop);
      }
      if (s->inPosition && !s->moving) {
        auto encoder = position(p.axis);
        if (!encoder) return abandon(encoder.error());
        const double window = profiles_[index(p.axis)].windowDeg;
        // Half a resolution step of slack: the encoder reading is rounded to 0.00001 deg.
        if (std::abs(*encoder - p.targetDeg) <= window + 0.5 * icd::kResolutionDeg) {
          p.done = true;
          p.report = AxisMoveReport{p.axis, p.targetDeg, *encoder};
        } else if (++p.rechecks > options_.encoderRechecks) {
          return abandon(Error{Errc::DeviceFault, "turntable: " + axisTag(p.axis) +
                                                      " reports in position but its encoder reads " +
                                                      fmtDeg(*encoder) + ", outside the window " +
                                                      fmtDeg(window) + " of " + fmtDeg(p.targetDeg) +
                                                      " after " + std::to_string(p.rechecks) + " checks"});
        }
      }
      allDone = allDone && p.done;
    }
    if (allDone) break;
    if (clock_.now() >= deadline) {
      std::string names;
      for (const auto& p : axes) {
        if (!p.done)
          names += (names.empty() ? "" : ", ") + axisTag(p.axis) + " (target " + fmtDeg(p.targetDeg) + ")";
      }
      return abandon(
          Error{Errc::Timeout,
                "turntable: " + names + " not in position within " +
                    std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()) +
                    " ms"});
    }
    clock_.sleepFor(options_.pollInterval);
  }
  report.settledAt = clock_.now();
  for (const auto& p : axes) (p.axis == Axis::Outer ? report.outer : report.inner) = p.report;
  return report;
}

}  // namespace sb::devices
