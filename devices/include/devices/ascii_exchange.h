#pragma once
// The host side of a strict request/response ASCII link (turntable.md, star-simulator.md): one
// command line out, one reply line back, with what both ICDs ask of a host and what a trusted lab
// driver adds: a timeout per exchange, stale input drained before each command, the ICDs'
// resynchronisation after a timeout (wait 200 ms, discard all input, ask the identity and check
// it: replies carry no tag, so a late reply must never be taken for the next command's), bounded
// retries for idempotent queries only, the error queue drained after an ERR reply, and reconnect
// after a dropped link. The identity and error-queue queries are the handshake option
// (AsciiHandshake::scpi() is *IDN? and SYST:ERR?), so a controller that is not SCPI-like can use
// the exchange too. The drivers (turntable_driver.h, star_simulator_driver.h) put their codec on it.
//
// Threading: one thread (the driver's caller). Every call returns within a bound derived from the
// options; nothing waits forever.

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/result.h"
#include "devices/ascii_line.h"
#include "devices/clock.h"
#include "devices/transport.h"

namespace sb::devices {

// How the exchange learns whom it talks to and what went wrong; each query may be absent.
struct AsciiHandshake {
  // Sent (retried) at connect; its reply, which `isIdentity` must accept (nullptr: any line), is
  // the identity every resynchronisation compares with. Without one, connect only opens the link
  // and a resynchronisation is the wait and the discarded input alone, so a reply later than the
  // wait could be taken for the next command's.
  std::optional<std::string> identityQuery;
  bool (*isIdentity)(std::string_view reply) = nullptr;
  std::string identityFormat = "an identity";  // what `isIdentity` accepts, for messages
  // Read after an ERR reply until it answers code 0 (`<code>,"<text>"`, at most
  // AsciiExchangeOptions::maxErrorQueueDrain times), for the log and lastDrained().
  std::optional<std::string> errorQueueQuery;

  // *IDN? answered by "<vendor>,<model>,<serial>,<firmware>", and SYST:ERR? (both ICDs).
  static AsciiHandshake scpi();
  // Neither query.
  static AsciiHandshake none() { return {}; }
};

struct AsciiExchangeOptions {
  std::string device = "instrument";  // first word of every message: "turntable"
  AsciiHandshake handshake = AsciiHandshake::none();
  std::chrono::milliseconds replyTimeout{50};
  std::chrono::milliseconds resyncWait{200};  // both ICDs
  int queryRetries = 2;                       // extra attempts of an idempotent query
  // After a dropped link: how long to keep re-opening the transport, and how often.
  std::chrono::milliseconds reconnectTimeout{3000};
  std::chrono::milliseconds reconnectInterval{50};
  std::size_t maxErrorQueueDrain = 17;  // ICD depth 16 plus the overflow marker

  Status validate() const;  // InvalidArgument naming the field
};

// What one exchange is, for its messages and its retry policy.
struct AsciiRequest {
  std::string line;         // without LF: "AX1:POS?"
  bool idempotent = false;  // a query: may be re-sent after a timeout / garbled reply / reconnect
  std::chrono::milliseconds timeout{0};  // 0 = options.replyTimeout
  std::string context;                   // appended to error messages, e.g. "outer axis"
};

class AsciiExchange {
 public:
  // Owns the transport, borrows the clock (it must outlive the exchange).
  AsciiExchange(std::unique_ptr<ByteTransport> transport, Clock& clock, AsciiExchangeOptions options);

  // Opens the transport and reads the identity query (retried); the reply becomes the identity
  // that every resynchronisation checks. Returns the identity line (empty without a query).
  Result<std::string> connect();
  void disconnect();
  bool connected() const { return connected_; }
  const std::string& identity() const { return identity_; }

  // Called after a reconnect has re-identified the instrument (the turntable re-enables its axes).
  void setReconnectHook(std::function<Status()> hook) { reconnectHook_ = std::move(hook); }

  // One exchange with the retry policy of `request`; `parse` turns the reply line (without CR LF)
  // into a value or an error. A reply the parser calls Protocol resynchronises the link; an ERR
  // reply (DeviceRefused / DeviceFault) drains the error queue and is returned with `context` added.
  template <class T, class Parse>
  Result<T> transact(const AsciiRequest& request, Parse&& parse);

  // Waits resyncWait, discards all input, sends the identity query and checks the reply against
  // the identity.
  Status resync();
  // Closes and re-opens the transport until reconnectTimeout, then re-identifies and runs the hook.
  Status reconnect();

  // What the error queue held at the last drain (for logs and tests).
  const std::vector<ascii::CodeText>& lastDrained() const { return lastDrained_; }
  std::uint64_t resyncCount() const { return resyncs_; }
  std::uint64_t reconnectCount() const { return reconnects_; }
  std::string describeLink() const { return transport_->describe(); }
  Clock& clock() { return clock_; }
  const AsciiExchangeOptions& options() const { return options_; }

 private:
  // Drains stale input, sends `line` + LF, reads one reply line within `timeout`. Timeout and
  // Disconnected are returned as they are (the caller decides about resync / reconnect).
  Result<std::string> exchangeOnce(std::string_view line, Nanos timeout);
  Result<std::string> readLine(Nanos deadline);
  void drainErrorQueue();
  std::string where(const AsciiRequest& request) const;

  std::unique_ptr<ByteTransport> transport_;
  Clock& clock_;
  AsciiExchangeOptions options_;
  ascii::LineSplitter splitter_;
  std::vector<ascii::Line> lines_;  // complete lines read, not yet consumed
  std::string identity_;
  bool connected_ = false;
  bool trusted_ = false;  // false after a timeout until a resync succeeds
  std::function<Status()> reconnectHook_;
  std::vector<ascii::CodeText> lastDrained_;
  std::uint64_t resyncs_ = 0;
  std::uint64_t reconnects_ = 0;
};

// ---- implementation of the template ----

template <class T, class Parse>
Result<T> AsciiExchange::transact(const AsciiRequest& request, Parse&& parse) {
  if (!connected_) {
    return fail(Errc::Disconnected,
                options_.device + ": not connected (" + request.line + where(request) + ")");
  }
  const Nanos timeout = request.timeout.count() > 0 ? Nanos{request.timeout} : Nanos{options_.replyTimeout};
  const int attempts = request.idempotent ? 1 + options_.queryRetries : 1;
  Error last{Errc::Timeout, options_.device + ": " + request.line + " not sent"};
  for (int attempt = 0; attempt < attempts; ++attempt) {
    if (!trusted_) {
      if (auto r = resync(); !r) {
        last = r.error();
        if (last.code == Errc::Disconnected) {
          if (auto c = reconnect(); !c) return tl::unexpected(c.error());
        }
        continue;
      }
    }
    auto reply = exchangeOnce(request.line, timeout);
    if (!reply) {
      last = reply.error();
      last.message += where(request);
      if (last.code == Errc::Timeout) {
        trusted_ = false;  // a late reply may still come: resync before the next command
      } else if (last.code == Errc::Disconnected) {
        if (auto c = reconnect(); !c) {
          Error e = c.error();
          e.message = last.message + "; " + e.message;
          return tl::unexpected(std::move(e));
        }
      }
      continue;
    }
    Result<T> value = parse(std::string_view(*reply));
    if (value) return value;
    Error error = value.error();
    error.message += where(request);
    if (error.code == Errc::DeviceRefused || error.code == Errc::DeviceFault) {
      drainErrorQueue();
      return tl::unexpected(std::move(error));
    }
    if (error.code == Errc::Protocol) {
      trusted_ = false;  // what came may be another command's reply
      last = std::move(error);
      continue;
    }
    return tl::unexpected(std::move(error));
  }
  if (!request.idempotent && last.code != Errc::Protocol) {
    last.message += " (a setting: not re-sent)";
  }
  if (!trusted_) {
    // Leave the link resynchronised when possible, so that the caller's next command is safe.
    (void)resync();
  }
  return tl::unexpected(std::move(last));
}

}  // namespace sb::devices
