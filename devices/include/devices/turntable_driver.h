#pragma once
// The real turntable driver: the turntable codec (turntable_codec.h) on a ByteTransport
// (serial, TCP port 5025, or an in-process loopback), through AsciiExchange for timeouts, resync,
// retries of queries and reconnects. docs/drivers.md lists the timeouts and error texts.
//
// Threading: one thread, as the Turntable interface says.

#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "devices/ascii_exchange.h"
#include "devices/clock.h"
#include "devices/transport.h"
#include "devices/turntable.h"
#include "devices/turntable_icd.h"

namespace sb::devices {

struct TurntableDriverOptions {
  std::chrono::milliseconds replyTimeout = turntable_icd::kReplyTimeout;
  std::chrono::milliseconds resetTimeout = turntable_icd::kResetTimeout;  // *RST
  std::chrono::milliseconds resyncWait = turntable_icd::kResyncWait;
  int queryRetries = 2;
  std::chrono::milliseconds reconnectTimeout{3000};
  std::chrono::milliseconds pollInterval{5};  // AXn:STAT? while a move settles
  // Move deadline = motion time from distance, rate and acceleration + dwell, times factor, + margin.
  double moveTimeoutFactor = 1.5;
  std::chrono::milliseconds moveTimeoutMargin{2000};
  // "In position" with the encoder outside the window: re-checked this many times before failing.
  int encoderRechecks = 20;
  // Profile applied at connect (nullopt: leave the controller's).
  std::optional<MotionProfile> profile;

  Status validate() const;
};

class TurntableDriver final : public Turntable {
 public:
  // Owns the transport, borrows the clock. Throws std::invalid_argument on bad options (setup).
  TurntableDriver(std::unique_ptr<ByteTransport> transport, Clock& clock,
                  TurntableDriverOptions options = {});

  Status connect() override;
  void disconnect() override;
  Result<std::string> identify() override;
  Result<MoveReport> move(std::optional<double> outerDeg, std::optional<double> innerDeg) override;
  Result<double> position(Axis axis) override;
  Result<double> target(Axis axis) override;
  Result<AxisStatus> status(Axis axis) override;
  Result<AxisLimits> limits(Axis axis) override;
  Result<MotionProfile> profile(Axis axis) override;
  Status setProfile(Axis axis, const MotionProfile& profile) override;
  Status stop() override;
  Status clearFault(Axis axis) override;

  // *RST (2 s timeout); re-reads the profiles.
  Status reset();
  // The deadline move() allows for `distanceDeg` under `profile` (for tests and docs).
  Nanos moveTimeout(double distanceDeg, const MotionProfile& profile) const;

  std::uint64_t reconnects() const override { return exchange_.reconnectCount(); }
  std::uint64_t resyncs() const override { return exchange_.resyncCount(); }
  const AsciiExchange& exchange() const { return exchange_; }

 private:
  static std::size_t index(Axis axis) { return axis == Axis::Outer ? 0 : 1; }
  Status enableBoth();
  Status readAxisSetup(Axis axis);
  Status setting(const std::string& line, Axis axis, bool hasAxis, std::chrono::milliseconds timeout = {});
  Result<AxisStatus> axisStatus(Axis axis);
  Status checkStatus(Axis axis, const AxisStatus& status, double targetDeg) const;
  // AXn:POS; when its reply is lost or garbled (or the link dropped), AXn:TARG? decides whether
  // the controller took it. `uncertain` is set when not even that could be learnt.
  Status commandTarget(Axis axis, double targetDeg, const std::string& line, bool& uncertain);
  // Stops (AXn:STOP) each of `axes`; the error of a failed move, with what was stopped added.
  Error abandonMove(Error error, const std::vector<Axis>& axes);

  AsciiExchange exchange_;
  Clock& clock_;
  TurntableDriverOptions options_;
  std::array<AxisLimits, 2> limits_{};
  std::array<MotionProfile, 2> profiles_{};
};

}  // namespace sb::devices
