#include "acquisition/motion_limits.h"

#include <fmt/core.h>

#include <cmath>
#include <utility>

namespace sb::acq {

using devices::Axis;

Status checkMotionTarget(const TurntableConfig& turntable, Axis axis, double deg, std::string_view origin) {
  const char* name = devices::axisName(axis);
  if (!std::isfinite(deg)) return fail(Errc::Config, fmt::format("{} {}: not a finite angle", name, deg));
  const devices::AxisLimits& limits = turntable.axis(axis).limits;
  const bool below = deg < limits.minDeg;
  if (!below && deg <= limits.maxDeg) return {};
  return fail(Errc::Config, fmt::format("{} {}: {} [turntable.{}] {} = {} ({})", name, deg,
                                        below ? "below" : "beyond", name, below ? "min_deg" : "max_deg",
                                        below ? limits.minDeg : limits.maxDeg, origin));
}

Status checkPlanMotion(const Plan& plan, const TurntableConfig& turntable, std::string_view origin) {
  for (const auto& seq : plan.sequences) {
    for (const auto& pos : seq.positions) {
      const std::optional<double> angles[] = {pos.outerDeg, pos.innerDeg, pos.approachOuterDeg,
                                              pos.approachInnerDeg};
      for (int i = 0; i < 4; ++i) {
        if (!angles[i]) continue;
        const Axis axis = i % 2 == 0 ? Axis::Outer : Axis::Inner;
        if (auto s = checkMotionTarget(turntable, axis, *angles[i], origin); !s) {
          return fail(Errc::Config, fmt::format("plan: sequence \"{}\" position {}{}: {}", seq.name,
                                                pos.ordinal, i < 2 ? "" : " (approach)", s.error().message));
        }
      }
    }
  }
  return {};
}

LimitGuardedTurntable::LimitGuardedTurntable(std::unique_ptr<devices::Turntable> inner,
                                             const TurntableConfig& limits, std::string origin)
    : inner_(std::move(inner)), limits_(limits), origin_(std::move(origin)) {}

Result<devices::MoveReport> LimitGuardedTurntable::move(std::optional<double> outerDeg,
                                                        std::optional<double> innerDeg) {
  if (outerDeg) {
    if (auto s = checkMotionTarget(limits_, Axis::Outer, *outerDeg, origin_); !s)
      return tl::unexpected(s.error());
  }
  if (innerDeg) {
    if (auto s = checkMotionTarget(limits_, Axis::Inner, *innerDeg, origin_); !s)
      return tl::unexpected(s.error());
  }
  return inner_->move(outerDeg, innerDeg);
}

}  // namespace sb::acq
