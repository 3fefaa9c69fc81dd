#pragma once
// `type = "random_positions"`: seeded uniform positions in a rectangle of both axes, analysed for
// the random error (the per-position scatter).

#include <cstdint>
#include <string>
#include <string_view>

#include "acquisition/procedure.h"
#include "devices/turntable.h"

namespace sb::acq {

struct RandomPositions {
  static constexpr std::string_view kKind = "random_positions";
  static constexpr Approach kDefaultApproach = Approach::Direct;
  static constexpr std::string_view kAnalysis = analysis_tag::kRandomError;

  int count = 100;
  std::uint64_t seed = 1;  // the same seed draws the same positions
  devices::AxisLimits outer{-9.0, 9.0};
  devices::AxisLimits inner{-9.0, 9.0};

  void read(detail::TableReader& reader, const ProcedureSettings& settings, const BenchConfig& bench);
  void expand(const ProcedureSettings& settings, PlanBuilder& plan) const;
  std::string describe() const;
};

}  // namespace sb::acq
