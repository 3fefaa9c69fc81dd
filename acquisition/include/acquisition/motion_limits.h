#pragma once
// The bench file's software limits ([turntable.outer] / [turntable.inner] min_deg, max_deg),
// enforced by the host before a byte is sent. The controller has limits of its own (AXn:LIM?),
// but a real controller's may be wider than the bench's mechanics allow (stops, cables, a mounted
// sensor), and the bench file is where the operator says so.
//
// Two layers, so that no path that moves the turntable can forget them:
//  - checkMotionTarget() / checkPlanMotion(): up-front validation of what a command or a plan
//    will command, before anything is wired or connected (connecting enables the axes);
//  - LimitGuardedTurntable: the Turntable every wiring hands out, which refuses an out-of-limit
//    move() without passing anything to the driver beneath.
// Both refuse with Errc::Config (exit 2) and one message naming the axis, the angle, the limit
// and the bench-file key: "outer 20: beyond [turntable.outer] max_deg = 10 (bench file B)".

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "acquisition/bench_config.h"
#include "acquisition/plan.h"
#include "analysis/result.h"
#include "devices/turntable.h"

namespace sb::acq {

// `origin` names where the limits come from, for the message: "bench file B".
Status checkMotionTarget(const TurntableConfig& turntable, devices::Axis axis, double deg,
                         std::string_view origin);

// Every commanded and approach angle of the plan (expandPlan() checks them too; this one names the
// bench-file key and stays with the motion guard whatever the plan's own validation becomes).
Status checkPlanMotion(const Plan& plan, const TurntableConfig& turntable, std::string_view origin);

// Owns the driver it guards. Everything but move() passes straight through.
class LimitGuardedTurntable final : public devices::Turntable {
 public:
  LimitGuardedTurntable(std::unique_ptr<devices::Turntable> inner, const TurntableConfig& limits,
                        std::string origin);

  Status connect() override { return inner_->connect(); }
  void disconnect() override { inner_->disconnect(); }
  Result<std::string> identify() override { return inner_->identify(); }
  // Both targets are checked before either is passed on.
  Result<devices::MoveReport> move(std::optional<double> outerDeg, std::optional<double> innerDeg) override;
  Result<double> position(devices::Axis axis) override { return inner_->position(axis); }
  Result<double> target(devices::Axis axis) override { return inner_->target(axis); }
  Result<devices::AxisStatus> status(devices::Axis axis) override { return inner_->status(axis); }
  Result<devices::AxisLimits> limits(devices::Axis axis) override { return inner_->limits(axis); }
  Result<devices::MotionProfile> profile(devices::Axis axis) override { return inner_->profile(axis); }
  Status setProfile(devices::Axis axis, const devices::MotionProfile& profile) override {
    return inner_->setProfile(axis, profile);
  }
  Status stop() override { return inner_->stop(); }
  Status clearFault(devices::Axis axis) override { return inner_->clearFault(axis); }
  std::uint64_t reconnects() const override { return inner_->reconnects(); }
  std::uint64_t resyncs() const override { return inner_->resyncs(); }

  devices::Turntable& guarded() { return *inner_; }

 private:
  std::unique_ptr<devices::Turntable> inner_;
  TurntableConfig limits_;
  std::string origin_;
};

}  // namespace sb::acq
