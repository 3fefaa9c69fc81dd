#pragma once
// `type = "scurve"`: one scan of one axis at a fixed angle of the other, analysed as an S-curve.

#include <string>
#include <string_view>

#include "acquisition/procedure.h"
#include "acquisition/procedures/scan_line.h"

namespace sb::acq {

struct SCurveScan : ScanLine {
  static constexpr std::string_view kKind = "scurve";
  // S-curves are measured from one side (the paper's relative increments assume it).
  static constexpr Approach kDefaultApproach = Approach::Positive;
  static constexpr std::string_view kAnalysis = analysis_tag::kSCurve;

  double holdDeg = 0.0;  // the other axis' angle

  void read(detail::TableReader& reader, const ProcedureSettings& settings, const BenchConfig& bench);
  void expand(const ProcedureSettings& settings, PlanBuilder& plan) const;
  std::string describe() const;  // the --dry-run line's details
};

}  // namespace sb::acq
