#include "devices/star_simulator_driver.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "devices/star_simulator_codec.h"
#include "devices/star_simulator_icd.h"

namespace sb::devices {
namespace ssp = star_simulator_codec;
namespace icd = star_simulator_icd;

namespace {

std::string lineOf(const ssp::Command& command) {
  std::string text = ssp::formatCommand(command);
  if (!text.empty() && text.back() == '\n') text.pop_back();
  return text;
}

AsciiExchangeOptions exchangeOptions(const StarSimulatorDriverOptions& o) {
  if (auto v = o.validate(); !v) throw std::invalid_argument(v.error().message);
  AsciiExchangeOptions e;
  e.device = std::string(ssp::kDialect.device);
  e.handshake = AsciiHandshake::scpi();
  e.replyTimeout = o.replyTimeout;
  e.resyncWait = o.resyncWait;
  e.queryRetries = o.queryRetries;
  e.reconnectTimeout = o.reconnectTimeout;
  return e;
}

long long msOf(Nanos t) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(t).count();
}

}  // namespace

Status StarSimulatorDriverOptions::validate() const {
  if (replyTimeout.count() <= 0)
    return fail(Errc::InvalidArgument, "star simulator driver: replyTimeout must be > 0");
  if (pollInterval.count() <= 0)
    return fail(Errc::InvalidArgument, "star simulator driver: pollInterval must be > 0");
  return {};
}

StarSimulatorDriver::StarSimulatorDriver(std::unique_ptr<ByteTransport> transport, Clock& clock,
                                         StarSimulatorDriverOptions options)
    : exchange_(std::move(transport), clock, exchangeOptions(options)), clock_(clock), options_(options) {}

Status StarSimulatorDriver::setting(const std::string& line) {
  return exchange_.transact<void>(AsciiRequest{line, false, {}, {}}, [&](std::string_view reply) {
    return ascii::parseOkReply(ssp::kDialect, reply, line);
  });
}

Status StarSimulatorDriver::connect() {
  if (auto id = exchange_.connect(); !id) return tl::unexpected(id.error());
  return {};
}

void StarSimulatorDriver::disconnect() {
  exchange_.disconnect();
}

Result<std::string> StarSimulatorDriver::identify() {
  if (!exchange_.connected()) return fail(Errc::Disconnected, "star simulator: not connected (identify)");
  return exchange_.identity();
}

Status StarSimulatorDriver::reset() {
  return setting(lineOf(ssp::Command::reset()));
}

Status StarSimulatorDriver::setMagnitude(double magnitude) {
  auto line = ssp::formatSetMagnitude(magnitude);
  if (!line) {
    return fail(Errc::InvalidArgument,
                "star simulator: magnitude " + std::to_string(magnitude) + " is not a number");
  }
  std::string text = std::move(*line);
  if (!text.empty() && text.back() == '\n') text.pop_back();
  return setting(text);
}

Result<double> StarSimulatorDriver::magnitude() {
  return exchange_.transact<double>(AsciiRequest{"MAG?", true, {}, {}},
                                    [](std::string_view r) { return ssp::parseMagnitudeReply(r); });
}

Status StarSimulatorDriver::setBand(SpectralBand b) {
  return setting(lineOf(ssp::Command::setBand(b)));
}

Result<SpectralBand> StarSimulatorDriver::band() {
  return exchange_.transact<SpectralBand>(AsciiRequest{"BAND?", true, {}, {}},
                                          [](std::string_view r) { return ssp::parseBandReply(r); });
}

Status StarSimulatorDriver::setLamp(bool on) {
  return setting(lineOf(ssp::Command::setLamp(on)));
}

Result<bool> StarSimulatorDriver::lamp() {
  return exchange_.transact<bool>(AsciiRequest{"LAMP?", true, {}, {}},
                                  [](std::string_view r) { return ssp::parseLampReply(r); });
}

Result<StarSimulatorStatus> StarSimulatorDriver::status() {
  return exchange_.transact<StarSimulatorStatus>(AsciiRequest{"STAT?", true, {}, {}},
                                                 [](std::string_view r) { return ssp::parseStatusReply(r); });
}

Result<StarSimulatorState> StarSimulatorDriver::state() {
  StarSimulatorState s;
  auto m = magnitude();
  if (!m) return tl::unexpected(m.error());
  auto b = band();
  if (!b) return tl::unexpected(b.error());
  auto st = status();
  if (!st) return tl::unexpected(st.error());
  s.magnitude = *m;
  s.band = *b;
  s.status = *st;
  return s;
}

Result<Nanos> StarSimulatorDriver::waitStable(Nanos timeout) {
  if (timeout <= Nanos{0})
    return fail(Errc::InvalidArgument, "star simulator: waitStable timeout must be > 0");
  const Nanos start = clock_.now();
  const Nanos deadline = start + timeout;
  for (;;) {
    auto s = status();
    if (!s) return tl::unexpected(s.error());
    const std::string bits = " (STAT? = " + std::to_string(s->bits()) + ")";
    const auto faultWith = [&](std::string_view what, int code) {
      std::string message = "star simulator: ";
      message += what;
      message += " while waiting for stable output";
      message += bits;
      message += ": ";
      message += ascii::describeCode(ssp::kDialect, code);
      return fail(Errc::DeviceFault, std::move(message), code);
    };
    if (s->lampFailure) return faultWith("lamp failure", icd::kLampFailure);
    if (s->overTemperature) return faultWith("over temperature", icd::kOverTemperature);
    if (!s->lampOn) {
      return fail(Errc::NotUsable, "star simulator: lamp is off, output never becomes stable" + bits);
    }
    if (s->outputStable) return clock_.now() - start;
    if (clock_.now() >= deadline) {
      return fail(Errc::Timeout,
                  "star simulator: output not stable within " + std::to_string(msOf(timeout)) + " ms" + bits);
    }
    clock_.sleepFor(std::min<Nanos>(options_.pollInterval, deadline - clock_.now()));
  }
}

}  // namespace sb::devices
