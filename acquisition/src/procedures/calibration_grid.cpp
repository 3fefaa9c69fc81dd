#include "acquisition/procedures/calibration_grid.h"

#include <fmt/format.h>

#include <cmath>

#include "../plan_builder.h"
#include "procedure_common.h"

namespace sb::acq {

using detail::formatNumber;

namespace {

void readGridAxis(detail::TableReader& r, const char* axisName, devices::Axis which,
                  devices::AxisLimits& span, double& stepDeg, const BenchConfig& bench) {
  detail::readSpan(r, axisName, which, span, bench, true);
  const std::string stepKey = std::string(axisName) + "_step_deg";
  if (const auto step = r.number(stepKey)) {
    if (detail::checkStep(r, stepKey, *step))
      stepDeg = *step;
    else
      return;
  }
  const double intervals = (span.maxDeg - span.minDeg) / stepDeg;
  if (std::fabs(intervals - std::round(intervals)) > 1e-6) {
    r.bad(r.has(stepKey) ? stepKey : std::string(axisName) + "_max_deg",
          fmt::format("does not divide the {} range {} .. {} deg into whole steps", axisName,
                      formatNumber(span.minDeg), formatNumber(span.maxDeg)));
  } else if (intervals + 1.0 > detail::kMaxPositions) {
    r.bad(stepKey, "gives more than 100000 grid lines");
  }
}

}  // namespace

void CalibrationGrid::read(detail::TableReader& r, const ProcedureSettings& settings,
                           const BenchConfig& bench) {
  readGridAxis(r, "outer", devices::Axis::Outer, outer, outerStepDeg, bench);
  readGridAxis(r, "inner", devices::Axis::Inner, inner, innerStepDeg, bench);
  detail::checkRectangleApproach(r, settings, outer, inner, bench);
}

void CalibrationGrid::expand(const ProcedureSettings& settings, PlanBuilder& plan) const {
  const int nOuter = static_cast<int>(std::lround((outer.maxDeg - outer.minDeg) / outerStepDeg)) + 1;
  const int nInner = static_cast<int>(std::lround((inner.maxDeg - inner.minDeg) / innerStepDeg)) + 1;
  nlohmann::json j = plan.commonParameters();
  j["outer_min_deg"] = outer.minDeg;
  j["outer_max_deg"] = outer.maxDeg;
  j["outer_step_deg"] = outerStepDeg;
  j["inner_min_deg"] = inner.minDeg;
  j["inner_max_deg"] = inner.maxDeg;
  j["inner_step_deg"] = innerStepDeg;
  j["order"] = "outer-major";
  plan.beginSequence(settings.name, std::nullopt, j);
  // Outer-major raster: the inner frame (the lighter one) makes the frequent short moves.
  int index = 0;
  for (int io = 0; io < nOuter; ++io) {
    for (int ii = 0; ii < nInner; ++ii) {
      const double o = outer.minDeg + outerStepDeg * io;
      const double n = inner.minDeg + innerStepDeg * ii;
      const auto [ao, ai] = rectangleApproach(settings, o, n);
      plan.addMeasurement(index++, o, n, ao, ai, settings.samples);
    }
  }
}

std::string CalibrationGrid::describe() const {
  return fmt::format("outer {} .. {} deg every {} deg, inner {} .. {} deg every {} deg",
                     formatNumber(outer.minDeg), formatNumber(outer.maxDeg), formatNumber(outerStepDeg),
                     formatNumber(inner.minDeg), formatNumber(inner.maxDeg), formatNumber(innerStepDeg));
}

}  // namespace sb::acq
