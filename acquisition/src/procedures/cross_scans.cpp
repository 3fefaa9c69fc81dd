#include "acquisition/procedures/cross_scans.h"

#include <fmt/format.h>

#include "../plan_builder.h"
#include "procedure_common.h"

namespace sb::acq {

using detail::formatNumber;

void CrossScans::read(detail::TableReader& r, const ProcedureSettings& settings, const BenchConfig& bench) {
  const auto line = detail::readScanLine(r, *this, true, bench);
  r.read("cross_start_deg", crossStartDeg, detail::Range{-360.0, 360.0}, "deg");
  r.read("cross_step_deg", crossStepDeg, detail::Range{1e-6, 1.0}, "deg");
  r.read("cross_count", crossCount, detail::Range{2.0, 64.0}, "");
  const devices::Axis cross = detail::otherAxis(axis);
  if (detail::checkAngle(r, "start_deg", startDeg, axis, bench)) {
    const double lastDeg = startDeg + line.spanDeg;
    detail::checkAngle(r, line.extentKey, lastDeg, axis, bench,
                       fmt::format("the last position (number {})", count));
    detail::checkApproach(r, settings, settings.approach == Approach::Negative ? lastDeg : startDeg, axis,
                          bench);
  }
  detail::checkAngle(r, "cross_start_deg", crossStartDeg, cross, bench);
  detail::checkAngle(r, "cross_step_deg", crossStartDeg + (crossCount - 1) * crossStepDeg, cross, bench,
                     fmt::format("the last scan's angle (scan {})", crossCount));
  detail::checkScanSpan(r, settings, *this, line, startDeg, crossStartDeg, "");
}

void CrossScans::expand(const ProcedureSettings& settings, PlanBuilder& plan) const {
  const bool outerScanned = axis == devices::Axis::Outer;
  for (int k = 0; k < crossCount; ++k) {
    const double crossDeg = crossStartDeg + k * crossStepDeg;
    nlohmann::json parameters = plan.commonParameters();
    parameters["cross_index"] = k;
    parameters["cross_deg"] = crossDeg;
    detail::addScanSequence(plan, settings, *this, fmt::format("{}@cross{}", settings.name, k),
                            outerScanned ? startDeg : crossDeg, outerScanned ? crossDeg : startDeg,
                            std::move(parameters));
  }
}

std::string CrossScans::describe() const {
  return fmt::format("{} scans of {} from {} deg by {} deg x {} positions, {} from {} deg by {} deg",
                     crossCount, devices::axisName(axis), formatNumber(startDeg), formatNumber(stepDeg),
                     count, devices::axisName(detail::otherAxis(axis)), formatNumber(crossStartDeg),
                     formatNumber(crossStepDeg));
}

}  // namespace sb::acq
