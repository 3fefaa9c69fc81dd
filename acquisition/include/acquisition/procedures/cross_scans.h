#pragma once
// `type = "scurve_2d"`: one S-curve scan repeated at several angles of the other axis, a fraction
// of a pixel apart (one sequence each), to see whether the S-curve along x depends on the star's
// sub-pixel position along y. The paper's one-dimensional model assumes it does not; the
// analysis (analysis::Scurve2dResult) shows where that holds.

#include <string>
#include <string_view>

#include "acquisition/procedure.h"
#include "acquisition/procedures/scan_line.h"

namespace sb::acq {

struct CrossScans : ScanLine {
  static constexpr std::string_view kKind = "scurve_2d";
  static constexpr Approach kDefaultApproach = Approach::Positive;
  static constexpr std::string_view kAnalysis = analysis_tag::kSCurve2d;

  double crossStartDeg = 0.0;    // the other axis' angle of the first scan
  double crossStepDeg = 0.0025;  // between scans: an eighth of a pixel with the paper's optics
  int crossCount = 8;            // scans

  void read(detail::TableReader& reader, const ProcedureSettings& settings, const BenchConfig& bench);
  void expand(const ProcedureSettings& settings, PlanBuilder& plan) const;
  std::string describe() const;
};

}  // namespace sb::acq
