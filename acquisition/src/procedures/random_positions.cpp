#include "acquisition/procedures/random_positions.h"

#include <fmt/format.h>

#include "../plan_builder.h"
#include "analysis/random.h"
#include "procedure_common.h"

namespace sb::acq {

using detail::formatNumber;

void RandomPositions::read(detail::TableReader& r, const ProcedureSettings& settings,
                           const BenchConfig& bench) {
  r.read("count", count, detail::Range{1.0, detail::kMaxPositions}, "positions");
  if (const auto value = r.integer("seed")) {
    if (*value < 0)
      r.bad("seed", "must be >= 0");
    else
      seed = static_cast<std::uint64_t>(*value);
  } else if (!r.has("seed")) {
    r.missing("seed", "an integer >= 0, so the positions can be drawn again");
  }
  detail::readSpan(r, "outer", devices::Axis::Outer, outer, bench, false);
  detail::readSpan(r, "inner", devices::Axis::Inner, inner, bench, false);
  detail::checkRectangleApproach(r, settings, outer, inner, bench);
}

void RandomPositions::expand(const ProcedureSettings& settings, PlanBuilder& plan) const {
  nlohmann::json j = plan.commonParameters();
  j["count"] = count;
  j["seed"] = seed;
  j["outer_min_deg"] = outer.minDeg;
  j["outer_max_deg"] = outer.maxDeg;
  j["inner_min_deg"] = inner.minDeg;
  j["inner_max_deg"] = inner.maxDeg;
  plan.beginSequence(settings.name, std::nullopt, j);
  analysis::Random rng(seed);
  // Snapping to the resolution must not step outside the rectangle.
  const auto inside = [](double deg, const devices::AxisLimits& span) {
    double v = snapToResolution(deg);
    if (v > span.maxDeg) v = snapToResolution(v - kTurntableResolutionDeg);
    if (v < span.minDeg) v = snapToResolution(v + kTurntableResolutionDeg);
    return v;
  };
  for (int i = 0; i < count; ++i) {
    const double o = inside(rng.uniform(outer.minDeg, outer.maxDeg), outer);
    const double n = inside(rng.uniform(inner.minDeg, inner.maxDeg), inner);
    const auto [ao, ai] = rectangleApproach(settings, o, n);
    plan.addMeasurement(i, o, n, ao, ai, settings.samples);
  }
}

std::string RandomPositions::describe() const {
  return fmt::format("{} positions, seed {}, outer {} .. {} deg, inner {} .. {} deg", count, seed,
                     formatNumber(outer.minDeg), formatNumber(outer.maxDeg), formatNumber(inner.minDeg),
                     formatNumber(inner.maxDeg));
}

}  // namespace sb::acq
