#include "devices/ascii_exchange.h"

#include <spdlog/spdlog.h>

#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <utility>

namespace sb::devices {
namespace {

std::span<const std::uint8_t> asBytes(std::string_view text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

std::string msText(Nanos t) {
  return std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(t).count()) + " ms";
}

}  // namespace

AsciiHandshake AsciiHandshake::scpi() {
  AsciiHandshake h;
  h.identityQuery = "*IDN?";
  h.isIdentity = [](std::string_view reply) { return ascii::readIdentity(reply).has_value(); };
  h.identityFormat = "<vendor>,<model>,<serial>,<firmware>";
  h.errorQueueQuery = "SYST:ERR?";
  return h;
}

Status AsciiExchangeOptions::validate() const {
  if (device.empty()) return fail(Errc::InvalidArgument, "ascii exchange: device name is empty");
  for (const auto* query : {&handshake.identityQuery, &handshake.errorQueueQuery}) {
    if (*query && (query->value().empty() || query->value().find('\n') != std::string::npos)) {
      return fail(Errc::InvalidArgument, device + ": a handshake query must be one non-empty line");
    }
  }
  if (replyTimeout.count() <= 0) return fail(Errc::InvalidArgument, device + ": replyTimeout must be > 0");
  if (resyncWait.count() < 0) return fail(Errc::InvalidArgument, device + ": resyncWait must be >= 0");
  if (queryRetries < 0 || queryRetries > 10) {
    return fail(Errc::InvalidArgument, device + ": queryRetries must be 0 .. 10");
  }
  if (reconnectTimeout.count() < 0 || reconnectInterval.count() <= 0) {
    return fail(Errc::InvalidArgument, device + ": reconnectTimeout >= 0 and reconnectInterval > 0 required");
  }
  return {};
}

AsciiExchange::AsciiExchange(std::unique_ptr<ByteTransport> transport, Clock& clock,
                             AsciiExchangeOptions options)
    : transport_(std::move(transport)), clock_(clock), options_(std::move(options)) {
  if (!transport_) throw std::invalid_argument(options_.device + ": no transport given");
  if (auto v = options_.validate(); !v) throw std::invalid_argument(v.error().message);
}

std::string AsciiExchange::where(const AsciiRequest& request) const {
  return request.context.empty() ? std::string() : " (" + request.context + ")";
}

Result<std::string> AsciiExchange::connect() {
  if (!transport_->isOpen()) {
    if (auto o = transport_->open(); !o) {
      Error e = o.error();
      e.message = options_.device + ": cannot open " + transport_->describe() + ": " + e.message;
      return tl::unexpected(std::move(e));
    }
  }
  connected_ = true;
  trusted_ = true;
  identity_.clear();
  const AsciiHandshake& handshake = options_.handshake;
  if (!handshake.identityQuery) {
    spdlog::info("{}: connected on {}", options_.device, transport_->describe());
    return std::string();
  }
  // Before the identity is known any identity the handshake accepts is; later resyncs compare.
  const std::string& query = *handshake.identityQuery;
  auto id = transact<std::string>(
      AsciiRequest{query, true, {}, {}}, [&](std::string_view reply) -> Result<std::string> {
        if (handshake.isIdentity && !handshake.isIdentity(reply)) {
          return tl::unexpected(
              ascii::unexpectedReply(options_.device, query, handshake.identityFormat, reply));
        }
        return std::string(reply);
      });
  if (!id) {
    connected_ = false;
    transport_->close();
    return id;
  }
  identity_ = *id;
  spdlog::info("{}: connected on {}: {}", options_.device, transport_->describe(), identity_);
  return id;
}

void AsciiExchange::disconnect() {
  transport_->close();
  connected_ = false;
  splitter_.reset();
  lines_.clear();
}

Result<std::string> AsciiExchange::readLine(Nanos deadline) {
  std::array<std::uint8_t, 256> buffer{};
  while (lines_.empty()) {
    const Nanos remaining = deadline - clock_.now();
    if (remaining <= Nanos{0}) return fail(Errc::Timeout, "");
    auto n = transport_->read(buffer, remaining);
    if (!n) return tl::unexpected(n.error());
    splitter_.feed(std::span<const std::uint8_t>(buffer.data(), *n), lines_);
  }
  ascii::Line line = std::move(lines_.front());
  lines_.erase(lines_.begin());
  if (line.overLength) return std::string("<over-length line>");
  return std::string(ascii::stripLineEnd(line.text));
}

Result<std::string> AsciiExchange::exchangeOnce(std::string_view line, Nanos timeout) {
  // Anything pending now is not the reply to this command (a strict request/response link).
  transport_->discardInput();
  splitter_.reset();
  lines_.clear();
  std::string out(line);
  out += '\n';
  if (auto w = transport_->writeAll(asBytes(out), timeout); !w) {
    Error e = w.error();
    e.message = options_.device + ": cannot send '" + std::string(line) + "' on " + transport_->describe() +
                ": " + e.message;
    return tl::unexpected(std::move(e));
  }
  auto reply = readLine(clock_.now() + timeout);
  if (!reply) {
    Error e = reply.error();
    if (e.code == Errc::Timeout) {
      e.message = options_.device + ": no reply to '" + std::string(line) + "' within " + msText(timeout);
    } else {
      e.message = options_.device + ": link lost waiting for the reply to '" + std::string(line) + "' on " +
                  transport_->describe() + ": " + e.message;
    }
    return tl::unexpected(std::move(e));
  }
  return reply;
}

Status AsciiExchange::resync() {
  ++resyncs_;
  // The late reply, if any, arrives during the wait and is thrown away with everything else.
  clock_.sleepFor(options_.resyncWait);
  transport_->discardInput();
  splitter_.reset();
  lines_.clear();
  if (!options_.handshake.identityQuery) {
    trusted_ = true;
    return {};
  }
  const std::string& query = *options_.handshake.identityQuery;
  auto reply = exchangeOnce(query, options_.replyTimeout);
  if (!reply) {
    Error e = reply.error();
    e.message += " (resynchronising)";
    spdlog::warn("{}", e.message);
    return tl::unexpected(std::move(e));
  }
  if (!identity_.empty() && *reply != identity_) {
    spdlog::warn("{}: resync: {} answered '{}', expected '{}'", options_.device, query, *reply, identity_);
    std::string expected = "the identity '";
    expected += identity_;
    expected += '\'';
    return tl::unexpected(ascii::unexpectedReply(options_.device, query, expected, *reply));
  }
  trusted_ = true;
  return {};
}

Status AsciiExchange::reconnect() {
  ++reconnects_;
  spdlog::warn("{}: link on {} lost, reconnecting", options_.device, transport_->describe());
  transport_->close();
  splitter_.reset();
  lines_.clear();
  const Nanos deadline = clock_.now() + options_.reconnectTimeout;
  Error last{Errc::Disconnected, "not re-opened"};
  for (;;) {
    auto o = transport_->open();
    if (o) {
      auto r = resync();
      if (r) break;
      last = r.error();
      if (last.code == Errc::Disconnected) transport_->close();
    } else {
      last = o.error();
    }
    if (clock_.now() >= deadline) {
      transport_->close();
      connected_ = false;
      return fail(Errc::Disconnected, options_.device + ": link on " + transport_->describe() +
                                          " not re-established within " + msText(options_.reconnectTimeout) +
                                          ": " + last.message);
    }
    clock_.sleepFor(options_.reconnectInterval);
  }
  spdlog::info("{}: reconnected on {}", options_.device, transport_->describe());
  if (reconnectHook_) {
    if (auto h = reconnectHook_(); !h) return h;
  }
  return {};
}

void AsciiExchange::drainErrorQueue() {
  lastDrained_.clear();
  if (!options_.handshake.errorQueueQuery) return;
  const std::string& query = *options_.handshake.errorQueueQuery;
  for (std::size_t i = 0; i < options_.maxErrorQueueDrain; ++i) {
    auto reply = exchangeOnce(query, options_.replyTimeout);
    if (!reply) {
      if (reply.error().code == Errc::Timeout) trusted_ = false;
      spdlog::warn("{}: draining {}: {}", options_.device, query, reply.error().message);
      return;
    }
    auto entry = ascii::readCodeText(*reply);
    if (!entry) {
      trusted_ = false;
      spdlog::warn("{}: {} answered '{}'", options_.device, query, *reply);
      return;
    }
    if (entry->code == ascii::kNoError) break;
    spdlog::warn("{}: error queue held {},\"{}\"", options_.device, entry->code, entry->text);
    lastDrained_.push_back(std::move(*entry));
  }
}

}  // namespace sb::devices
