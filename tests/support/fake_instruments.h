#pragma once
// Scriptable stand-ins for the three instruments, on a shared (simulated) clock, for the runner's
// tests and benchmarks. Header-only: the test-support library links analysis only, and only the
// targets that include this header link devices.
//
// Physics is deliberately plain: a move takes a fixed time plus distance over rate, then the axes
// are at the target; the sensor exposes back to back on the host's time line (sensor clock =
// host clock + an offset) and sees the star at 511.5 + angle * kPxPerDeg on each axis, except
// while an axis was still moving during the exposure, when the spot is smeared kMovingOffsetPx
// away (so a stored sample taken during motion is easy to spot). Every call advances the clock
// by the time it would take, so a campaign on a SimulatedClock runs in a moment.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "devices/clock.h"
#include "devices/star_sensor_link.h"
#include "devices/star_simulator.h"
#include "devices/turntable.h"

namespace sb::testing {

using devices::Axis;
using devices::Nanos;
using namespace std::chrono_literals;

inline constexpr double kPxPerDeg = 1024.0 / 20.0;
inline constexpr double kMovingOffsetPx = 5.0;

class FakeTurntable final : public devices::Turntable {
 public:
  struct Move {
    std::optional<double> outerDeg;
    std::optional<double> innerDeg;
    Nanos commandedAt{0};
    Nanos settledAt{0};
  };

  explicit FakeTurntable(devices::Clock& clock) : clock_(clock) {}

  // Faults by move call (1-based, counting every call of move()).
  std::map<int, Error> moveErrors;
  // A following error on this axis at the given move call: the move fails with DeviceFault 201,
  // the axis' status shows the fault until clearFault().
  std::map<int, Axis> followingErrorAtMove;
  bool emergencyStop = false;
  Nanos moveOverhead = 50ms;  // dwell and servo settling, whatever the distance
  double rateDegPerS = 10.0;
  Nanos exchangeTime{0};  // every other exchange

  Status connect() override {
    connected_ = true;
    return {};
  }
  void disconnect() override { connected_ = false; }
  Result<std::string> identify() override { return std::string("Fake,TT-FAKE,0001,1.0"); }

  Result<devices::MoveReport> move(std::optional<double> outerDeg, std::optional<double> innerDeg) override {
    ++moveCalls_;
    if (emergencyStop)
      return fail(Errc::DeviceRefused, "turntable: AX1:POS refused: ERR 203 emergency stop", 203);
    for (int i = 0; i < 2; ++i) {
      if (fault_[i]) return fail(Errc::DeviceRefused, "turntable: axis in fault (ERR 201)", 201);
    }
    if (auto it = moveErrors.find(moveCalls_); it != moveErrors.end()) {
      clock_.sleepFor(100ms);
      return tl::unexpected(it->second);
    }
    const Nanos commanded = clock_.now();
    double distance = 0.0;
    if (outerDeg) distance = std::max(distance, std::abs(*outerDeg - outer_));
    if (innerDeg) distance = std::max(distance, std::abs(*innerDeg - inner_));
    const Nanos travel =
        std::chrono::duration_cast<Nanos>(std::chrono::duration<double>(distance / rateDegPerS));
    if (auto it = followingErrorAtMove.find(moveCalls_); it != followingErrorAtMove.end()) {
      clock_.sleepFor(travel / 2);
      fault_[index(it->second)] = true;
      movingUntil_ = clock_.now();
      return fail(
          Errc::DeviceFault,
          std::string("turntable: ") + devices::axisName(it->second) + " axis following error (status bit 3)",
          201);
    }
    clock_.sleepFor(travel + moveOverhead);
    if (outerDeg) outer_ = *outerDeg;
    if (innerDeg) inner_ = *innerDeg;
    const Nanos settled = clock_.now();
    // The axes are in motion up to the end of travel; the dwell is spent inside the window.
    movingUntil_ = commanded + travel;
    moves_.push_back(Move{outerDeg, innerDeg, commanded, settled});
    devices::MoveReport report;
    if (outerDeg) report.outer = devices::AxisMoveReport{Axis::Outer, *outerDeg, outer_};
    if (innerDeg) report.inner = devices::AxisMoveReport{Axis::Inner, *innerDeg, inner_};
    report.commandedAt = commanded;
    report.settledAt = settled;
    return report;
  }

  Result<double> position(Axis axis) override {
    clock_.sleepFor(exchangeTime);
    return axis == Axis::Outer ? outer_ : inner_;
  }
  // A failed move here never starts: each axis is going where it stands.
  Result<double> target(Axis axis) override {
    clock_.sleepFor(exchangeTime);
    ++targetQueries_;
    return axis == Axis::Outer ? outer_ : inner_;
  }
  Result<devices::AxisStatus> status(Axis axis) override {
    clock_.sleepFor(exchangeTime);
    devices::AxisStatus s;
    s.enabled = true;
    s.inPosition = !fault_[index(axis)];
    s.fault = fault_[index(axis)];
    s.emergencyStop = emergencyStop;
    return s;
  }
  Result<devices::AxisLimits> limits(Axis axis) override {
    return axis == Axis::Outer ? devices::AxisLimits{-180.0, 180.0} : devices::AxisLimits{-90.0, 90.0};
  }
  Result<devices::MotionProfile> profile(Axis axis) override { return profile_[index(axis)]; }
  Status setProfile(Axis axis, const devices::MotionProfile& p) override {
    profile_[index(axis)] = p;
    return {};
  }
  Status stop() override {
    ++stops_;
    return {};
  }
  Status clearFault(Axis axis) override {
    clock_.sleepFor(exchangeTime);
    ++clears_;
    fault_[index(axis)] = false;
    return {};
  }
  std::uint64_t reconnects() const override { return 0; }  // a fake link is never lost
  std::uint64_t resyncs() const override { return 0; }

  // The angles the sensor sees at t, and whether an axis was moving then.
  double outerDeg() const { return outer_; }
  double innerDeg() const { return inner_; }
  bool movingAt(Nanos from, Nanos to) const { return from < movingUntil_ && to > lastCommandedAt(); }
  Nanos movingUntil() const { return movingUntil_; }

  const std::vector<Move>& moves() const { return moves_; }
  int moveCalls() const { return moveCalls_; }
  int stops() const { return stops_; }
  int targetQueries() const { return targetQueries_; }
  int clears() const { return clears_; }
  bool connected() const { return connected_; }

 private:
  static int index(Axis axis) { return axis == Axis::Outer ? 0 : 1; }
  Nanos lastCommandedAt() const { return moves_.empty() ? Nanos{0} : moves_.back().commandedAt; }

  devices::Clock& clock_;
  bool connected_ = false;
  double outer_ = 0.0;
  double inner_ = 0.0;
  bool fault_[2] = {false, false};
  devices::MotionProfile profile_[2];
  std::vector<Move> moves_;
  Nanos movingUntil_{0};
  int moveCalls_ = 0;
  int stops_ = 0;
  int targetQueries_ = 0;
  int clears_ = 0;
};

class FakeStarSimulator final : public devices::StarSimulator {
 public:
  explicit FakeStarSimulator(devices::Clock& clock) : clock_(clock) {}

  Nanos settle = 2s;
  // The lamp fails at this waitStable() call (1-based), -1 never.
  int lampFailureAtWait = -1;

  Status connect() override { return {}; }
  void disconnect() override {}
  Result<std::string> identify() override { return std::string("Fake,SS-FAKE,0002,1.0"); }
  Status reset() override {
    lampOn_ = false;
    lampFailure_ = false;
    return {};
  }
  Status setMagnitude(double magnitude) override {
    magnitude_ = magnitude;
    restartSettle();
    return {};
  }
  Result<double> magnitude() override { return magnitude_; }
  Status setBand(devices::SpectralBand band) override {
    band_ = band;
    restartSettle();
    return {};
  }
  Result<devices::SpectralBand> band() override { return band_; }
  Status setLamp(bool on) override {
    ++lampCommands_;
    if (on && lampFailure_) return fail(Errc::DeviceRefused, "star simulator: LAMP ON refused: ERR 301", 301);
    lampOn_ = on;
    if (on) restartSettle();
    return {};
  }
  Result<devices::StarSimulatorStatus> status() override { return statusNow(); }
  Result<devices::StarSimulatorState> state() override {
    return devices::StarSimulatorState{magnitude_, band_, statusNow()};
  }
  std::uint64_t reconnects() const override { return 0; }  // a fake link is never lost
  std::uint64_t resyncs() const override { return 0; }
  Result<Nanos> waitStable(Nanos timeout) override {
    ++waits_;
    if (waits_ == lampFailureAtWait) {
      lampFailure_ = true;
      lampOn_ = false;
    }
    if (lampFailure_) return fail(Errc::DeviceFault, "star simulator: lamp failure (STAT? bit 2)", 301);
    if (!lampOn_) return fail(Errc::Timeout, "star simulator: output not stable: lamp off");
    const Nanos now = clock_.now();
    if (stableAt_ <= now) return Nanos{0};
    if (stableAt_ - now > timeout) {
      clock_.sleepFor(timeout);
      return fail(Errc::Timeout, "star simulator: output not stable within the timeout");
    }
    clock_.sleepUntil(stableAt_);
    return stableAt_ - now;
  }

  bool lampOn() const { return lampOn_; }
  bool lit(Nanos t) const { return lampOn_ && !lampFailure_ && t >= stableAt_; }
  int lampCommands() const { return lampCommands_; }

 private:
  void restartSettle() { stableAt_ = clock_.now() + settle; }
  devices::StarSimulatorStatus statusNow() const {
    devices::StarSimulatorStatus s;
    s.lampOn = lampOn_;
    s.outputStable = lampOn_ && clock_.now() >= stableAt_;
    s.lampFailure = lampFailure_;
    return s;
  }

  devices::Clock& clock_;
  double magnitude_ = 4.0;
  devices::SpectralBand band_;
  bool lampOn_ = false;
  bool lampFailure_ = false;
  Nanos stableAt_{0};
  int waits_ = 0;
  int lampCommands_ = 0;
};

class FakeSensorLink final : public devices::StarSensorLink {
 public:
  FakeSensorLink(devices::Clock& clock, const FakeTurntable& turntable)
      : clock_(clock), turntable_(turntable) {}

  Nanos period = 200ms;
  Nanos exposure = 140ms;
  Nanos latency = 2ms;                       // star list after the end of its exposure (ICD: < 5 ms)
  std::uint64_t sensorOffsetUs = 7'000'000;  // sensor clock = host clock + this
  std::uint64_t estimateValidAfter = 10;     // star lists returned before clockEstimate() is valid
  bool windows = false;                      // a 3x3 window after each star list
  // Applied to every star list before it is returned (star lost, second star, flags ...).
  std::function<void(devices::StarList&)> mutate;
  // No frame arrives in [from, to) (a silent link: the host times out).
  std::optional<std::pair<Nanos, Nanos>> silence;

  Status open() override {
    open_ = true;
    return {};
  }
  void close() override { open_ = false; }

  Result<devices::ReceivedFrame> next(Nanos timeout) override {
    const Nanos deadline = clock_.now() + timeout;
    if (pendingWindow_) {
      auto w = std::move(*pendingWindow_);
      pendingWindow_.reset();
      return w;
    }
    for (;;) {
      const Nanos listAt = arrival(index_);
      const Nanos healthAt = healthArrival(healthIndex_);
      const Nanos at = std::min(listAt, healthAt);
      if (at > deadline) {
        clock_.sleepUntil(deadline);
        return fail(Errc::Timeout, "sensor: no frame within the timeout");
      }
      clock_.sleepUntil(at);
      if (silence && at >= silence->first && at < silence->second) {
        (at == listAt ? index_ : healthIndex_)++;
        continue;
      }
      if (healthAt < listAt) {
        ++healthIndex_;
        ++counters_.healthFrames;
        ++counters_.framesAccepted;
        devices::HealthFrame h;
        h.sensorTimeUs = sensorUs(healthAt);
        h.temperatureCentiC = 2400;
        return devices::ReceivedFrame{h, healthAt};
      }
      devices::StarList list = render(index_++);
      ++counters_.starLists;
      ++counters_.framesAccepted;
      ++listsReturned_;
      estimator_.samples = listsReturned_;
      if (windows && !list.stars.empty()) {
        devices::StarWindow w;
        w.frameCounter = list.frameCounter;
        w.col0 = static_cast<std::uint16_t>(list.stars[0].xPx - 1);
        w.row0 = static_cast<std::uint16_t>(list.stars[0].yPx - 1);
        w.width = 3;
        w.height = 3;
        w.grey.assign(9, 10);
        pendingWindow_ = devices::ReceivedFrame{w, listAt};
        ++counters_.starWindows;
      }
      return devices::ReceivedFrame{std::move(list), listAt};
    }
  }

  void discardPending() override {
    const Nanos now = clock_.now();
    pendingWindow_.reset();
    while (arrival(index_) <= now) ++index_;
    while (healthArrival(healthIndex_) <= now) ++healthIndex_;
  }

  devices::LinkCounters counters() const override { return counters_; }
  devices::SensorClockEstimate clockEstimate() const override {
    devices::SensorClockEstimate e;
    e.offsetNs = -static_cast<double>(sensorOffsetUs) * 1000.0;
    e.samples = listsReturned_;
    e.valid = listsReturned_ >= estimateValidAfter;
    return e;
  }

  // Host time exposure k began.
  Nanos exposureStart(std::uint64_t k) const { return Nanos{static_cast<Nanos::rep>(k)} * period.count(); }
  std::uint64_t sensorUs(Nanos host) const {
    return static_cast<std::uint64_t>(host.count() / 1000) + sensorOffsetUs;
  }

 private:
  Nanos arrival(std::uint64_t k) const { return exposureStart(k) + exposure + latency; }
  Nanos healthArrival(std::uint64_t h) const { return Nanos{std::chrono::seconds(h + 1)} + 1ms; }

  devices::StarList render(std::uint64_t k) {
    devices::StarList list;
    const Nanos start = exposureStart(k);
    list.frameCounter = static_cast<std::uint32_t>(k);
    list.exposureMidUs = sensorUs(start + exposure / 2);
    list.exposureUs = static_cast<std::uint32_t>(exposure.count() / 1000);
    devices::StarRecord star;
    const bool moving = turntable_.movingAt(start, start + exposure);
    star.xPx = 511.5 + turntable_.outerDeg() * kPxPerDeg + (moving ? kMovingOffsetPx : 0.0);
    star.yPx = 511.5 + turntable_.innerDeg() * kPxPerDeg;
    // Q16.16 on the wire.
    star.xPx = std::round(star.xPx * 65536.0) / 65536.0;
    star.yPx = std::round(star.yPx * 65536.0) / 65536.0;
    star.greySum = 5000;
    star.peak = 180;
    star.pixelCount = 9;
    list.stars.push_back(star);
    if (mutate) mutate(list);
    return list;
  }

  devices::Clock& clock_;
  const FakeTurntable& turntable_;
  bool open_ = false;
  std::uint64_t index_ = 0;
  std::uint64_t healthIndex_ = 0;
  std::uint64_t listsReturned_ = 0;
  std::optional<devices::ReceivedFrame> pendingWindow_;
  devices::LinkCounters counters_;
  devices::SensorClockEstimate estimator_;
};

// The three fakes on one simulated clock.
struct FakeBench {
  devices::SimulatedClock clock;
  FakeTurntable turntable{clock};
  FakeStarSimulator starSimulator{clock};
  FakeSensorLink sensor{clock, turntable};
};

}  // namespace sb::testing
