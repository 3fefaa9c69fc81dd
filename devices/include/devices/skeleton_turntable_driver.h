#pragma once
// TEMPLATE: the smallest complete turntable driver, for an imaginary controller that is not
// SCPI-like. Copy it (and tests/devices/skeleton_turntable_driver_test.cpp) to start a driver
// for a new controller dialect; docs/extending.md walks through the steps. It is registered as
// driver = "skeleton" so that the registration is shown working, not to drive a real bench.
//
// The imaginary dialect: one command line out (LF), one reply line back (LF, a CR before it
// ignored), the reply "OK [payload]" or "NO <reason>".
//   HELLO            -> OK <identity>
//   GOTO <n> <deg>   -> OK                      n: 1 outer, 2 inner
//   WHERE <n>        -> OK <pos> <target> <bits>  bits as AXn:STAT? (devices/turntable.h)
//   HALT             -> OK                      both axes decelerate to rest
//   CLEAR <n>        -> OK                      clears the axis' fault
// What a real driver adds and this one leaves out, on purpose: resynchronisation after a lost
// reply, retries of idempotent queries, reconnects (devices/ascii_exchange.h has all three), the
// ICD's move deadline from the motion profile (turntable_driver.cpp). Limits and motion profiles
// are not in the dialect: those calls fail with DeviceRefused.

#include <chrono>
#include <memory>
#include <string>
#include <string_view>

#include "devices/driver_registry.h"
#include "devices/transport.h"
#include "devices/turntable.h"

namespace sb::devices {

inline constexpr std::string_view kSkeletonTurntableDriver = "skeleton";

// The codec: pure, no I/O. A real dialect gives it its own <dialect>_protocol.h/.cpp, tested
// byte for byte (tests/devices/turntable_codec_test.cpp).
namespace skeleton {
std::string helloCommand();                      // "HELLO\n"
std::string gotoCommand(Axis axis, double deg);  // "GOTO 1 12.50000\n"
std::string whereCommand(Axis axis);             // "WHERE 2\n"
std::string haltCommand();                       // "HALT\n"
std::string clearCommand(Axis axis);             // "CLEAR 1\n"
// "OK <payload>" -> the payload ("" for a bare OK); "NO <reason>" -> DeviceRefused; else Protocol.
Result<std::string> parseReply(std::string_view line);
struct AxisReading {
  double positionDeg = 0.0;
  double targetDeg = 0.0;
  AxisStatus status;
};
// The payload of WHERE: "<pos> <target> <bits>".
Result<AxisReading> parseWhere(std::string_view payload);
}  // namespace skeleton

struct SkeletonTurntableOptions {
  std::chrono::milliseconds replyTimeout{100};
  std::chrono::milliseconds pollInterval{10};  // WHERE while a move settles
  std::chrono::milliseconds moveTimeout{30000};
  double windowDeg = 0.0001;  // encoder within this of the target: arrived
};

class SkeletonTurntableDriver final : public Turntable {
 public:
  // Owns the transport, borrows the clock (the driver's only time line: never the system's).
  SkeletonTurntableDriver(std::unique_ptr<ByteTransport> transport, Clock& clock,
                          SkeletonTurntableOptions options = {});

  // Each call and what it sends: the Turntable interface mapped onto the dialect.
  Status connect() override;                      // open, HELLO
  Result<std::string> identify() override;        // HELLO's reply, as read at connect()
  void disconnect() override;                     // close
  Status stop() override;                         // HALT
  Status clearFault(Axis axis) override;          // CLEAR n
  Result<double> position(Axis axis) override;    // WHERE n, its first field
  Result<double> target(Axis axis) override;      // WHERE n, its second field
  Result<AxisStatus> status(Axis axis) override;  // WHERE n, its bits
  // GOTO for each given axis, then WHERE each until in position; HALT when that fails.
  Result<MoveReport> move(std::optional<double> outerDeg, std::optional<double> innerDeg) override;
  // Not in the dialect: DeviceRefused.
  Result<AxisLimits> limits(Axis axis) override;
  Result<MotionProfile> profile(Axis axis) override;
  Status setProfile(Axis axis, const MotionProfile& profile) override;
  std::uint64_t reconnects() const override { return 0; }  // never reconnects (see above)
  std::uint64_t resyncs() const override { return 0; }     // nor resynchronises

 private:
  // One exchange: stale input dropped, the command sent, one reply line parsed.
  Result<std::string> ask(const std::string& command);
  Result<skeleton::AxisReading> where(Axis axis);
  Result<AxisMoveReport> awaitArrival(Axis axis, double targetDeg, Nanos deadline);

  std::unique_ptr<ByteTransport> transport_;
  Clock& clock_;
  SkeletonTurntableOptions options_;
  std::string identity_;
  std::string received_;  // bytes of an unfinished reply line
};

// The registry's factory (standard_drivers.cpp): the bench file's reply timeout; no retries.
std::unique_ptr<Turntable> makeSkeletonTurntable(std::unique_ptr<ByteTransport> transport, Clock& clock,
                                                 const DriverSettings& settings);

}  // namespace sb::devices
