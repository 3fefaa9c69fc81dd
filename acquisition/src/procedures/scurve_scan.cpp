#include "acquisition/procedures/scurve_scan.h"

#include <fmt/format.h>

#include "../plan_builder.h"
#include "procedure_common.h"

namespace sb::acq {

using detail::formatNumber;

void SCurveScan::read(detail::TableReader& r, const ProcedureSettings& settings, const BenchConfig& bench) {
  const auto line = detail::readScanLine(r, *this, true, bench);
  r.read("hold_deg", holdDeg, detail::Range{-360.0, 360.0}, "deg");
  if (detail::checkAngle(r, "start_deg", startDeg, axis, bench)) {
    const double lastDeg = startDeg + line.spanDeg;
    detail::checkAngle(r, line.extentKey, lastDeg, axis, bench,
                       fmt::format("the last position (number {})", count));
    detail::checkApproach(r, settings, settings.approach == Approach::Negative ? lastDeg : startDeg, axis,
                          bench);
  }
  if (r.has("hold_deg")) detail::checkAngle(r, "hold_deg", holdDeg, detail::otherAxis(axis), bench);
  detail::checkScanSpan(r, settings, *this, line, startDeg, holdDeg, "");
}

void SCurveScan::expand(const ProcedureSettings& settings, PlanBuilder& plan) const {
  const bool outerScanned = axis == devices::Axis::Outer;
  detail::addScanSequence(plan, settings, *this, settings.name, outerScanned ? startDeg : holdDeg,
                          outerScanned ? holdDeg : startDeg, plan.commonParameters());
}

std::string SCurveScan::describe() const {
  return fmt::format("{} from {} deg by {} deg x {} positions, {} held at {} deg", devices::axisName(axis),
                     formatNumber(startDeg), formatNumber(stepDeg), count,
                     devices::axisName(detail::otherAxis(axis)), formatNumber(holdDeg));
}

}  // namespace sb::acq
