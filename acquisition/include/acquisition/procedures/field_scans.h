#pragma once
// `type = "scurve_field"`: the same S-curve scan repeated at several field points (one sequence
// each), to see how the S-curve changes across the field of view.

#include <string>
#include <string_view>
#include <vector>

#include "acquisition/procedure.h"
#include "acquisition/procedures/scan_line.h"

namespace sb::acq {

// startDeg is the offset of the first position from the field point along the scanned axis.
struct FieldScans : ScanLine {
  static constexpr std::string_view kKind = "scurve_field";
  static constexpr Approach kDefaultApproach = Approach::Positive;
  static constexpr std::string_view kAnalysis = analysis_tag::kSCurve;

  std::vector<double> fieldOuterDeg;  // outer-frame angles of the field points
  double fieldInnerDeg = 0.0;         // inner-frame angle of the field points

  void read(detail::TableReader& reader, const ProcedureSettings& settings, const BenchConfig& bench);
  void expand(const ProcedureSettings& settings, PlanBuilder& plan) const;
  std::string describe() const;
};

}  // namespace sb::acq
