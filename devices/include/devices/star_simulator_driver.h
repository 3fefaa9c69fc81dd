#pragma once
// The real star simulator driver: the star simulator codec (star_simulator_codec.h) on a
// ByteTransport, through AsciiExchange (100 ms reply timeout, resync, retried queries, reconnect).
// docs/drivers.md lists the timeouts and error texts.
//
// Threading: one thread, as the StarSimulator interface says.

#include <chrono>
#include <memory>
#include <string>

#include "devices/ascii_exchange.h"
#include "devices/clock.h"
#include "devices/star_simulator.h"
#include "devices/star_simulator_icd.h"
#include "devices/transport.h"

namespace sb::devices {

struct StarSimulatorDriverOptions {
  std::chrono::milliseconds replyTimeout = star_simulator_icd::kReplyTimeout;  // also *RST
  std::chrono::milliseconds resyncWait = star_simulator_icd::kResyncWait;
  int queryRetries = 2;
  std::chrono::milliseconds reconnectTimeout{3000};
  std::chrono::milliseconds pollInterval{20};  // STAT? while waiting for "output stable"

  Status validate() const;
};

class StarSimulatorDriver final : public StarSimulator {
 public:
  // Owns the transport, borrows the clock. Throws std::invalid_argument on bad options (setup).
  StarSimulatorDriver(std::unique_ptr<ByteTransport> transport, Clock& clock,
                      StarSimulatorDriverOptions options = {});

  Status connect() override;
  void disconnect() override;
  Result<std::string> identify() override;
  Status reset() override;
  Status setMagnitude(double magnitude) override;
  Result<double> magnitude() override;
  Status setBand(SpectralBand band) override;
  Result<SpectralBand> band() override;
  Status setLamp(bool on) override;
  Result<bool> lamp();
  Result<StarSimulatorStatus> status() override;
  Result<StarSimulatorState> state() override;
  // Polls STAT? every pollInterval until bit 1; lamp failure (301) / over temperature (302) or a
  // lamp that is off fail at once. star_simulator_icd::kMaxSettle is the ICD's bound for `timeout`.
  Result<Nanos> waitStable(Nanos timeout) override;
  Result<Nanos> waitStable() { return waitStable(Nanos{star_simulator_icd::kMaxSettle}); }

  std::uint64_t reconnects() const override { return exchange_.reconnectCount(); }
  std::uint64_t resyncs() const override { return exchange_.resyncCount(); }
  const AsciiExchange& exchange() const { return exchange_; }

 private:
  Status setting(const std::string& line);

  AsciiExchange exchange_;
  Clock& clock_;
  StarSimulatorDriverOptions options_;
};

}  // namespace sb::devices
