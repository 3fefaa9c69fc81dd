#pragma once
// `type = "grid"`: a raster of both axes (outer-major), for calibration over the field; analysed
// for the random error like random positions, and for the calibration (paper section 5).

#include <string>
#include <string_view>

#include "acquisition/procedure.h"
#include "devices/turntable.h"

namespace sb::acq {

struct CalibrationGrid {
  static constexpr std::string_view kKind = "grid";
  static constexpr Approach kDefaultApproach = Approach::Direct;
  static constexpr std::string_view kAnalysis = analysis_tag::kGrid;

  devices::AxisLimits outer{-8.0, 8.0};
  devices::AxisLimits inner{-8.0, 8.0};
  double outerStepDeg = 2.0;
  double innerStepDeg = 2.0;

  void read(detail::TableReader& reader, const ProcedureSettings& settings, const BenchConfig& bench);
  void expand(const ProcedureSettings& settings, PlanBuilder& plan) const;
  std::string describe() const;
};

}  // namespace sb::acq
