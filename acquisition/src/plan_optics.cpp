#include "acquisition/plan_optics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "config_reader.h"

namespace sb::acq {

using devices::Axis;

UsableImageArea usableImageArea(const BenchConfig& bench) {
  UsableImageArea a;
  a.detectorPx = bench.sensor.sim.optics.detectorPx;
  a.windowPx = bench.sensor.sim.onBoard.centroidWindowPx;
  const double margin = a.windowPx / 2 + 1.0;
  a.minXPx = a.minYPx = margin;
  a.maxXPx = a.maxYPx = (a.detectorPx - 1) - margin;
  return a;
}

namespace {

Result<analysis::ImagePoint> imageAt(const analysis::BenchGeometry& g, Axis axis, double deg,
                                     double otherDeg) {
  return axis == Axis::Outer ? g.imagePoint(deg, otherDeg) : g.imagePoint(otherDeg, deg);
}

bool insideAt(const analysis::BenchGeometry& g, const UsableImageArea& area, Axis axis, double deg,
              double otherDeg) {
  const auto p = imageAt(g, axis, deg, otherDeg);
  return p && area.contains(*p);
}

// The edge of the usable interval between an inside angle and an outside one, to well below the
// turntable's resolution.
double edgeBetween(const analysis::BenchGeometry& g, const UsableImageArea& area, Axis axis, double otherDeg,
                   double insideDeg, double outsideDeg) {
  for (int i = 0; i < 60 && std::fabs(outsideDeg - insideDeg) > 1e-9; ++i) {
    const double mid = 0.5 * (insideDeg + outsideDeg);
    (insideAt(g, area, axis, mid, otherDeg) ? insideDeg : outsideDeg) = mid;
  }
  return insideDeg;
}

std::string axisAngles(double outerDeg, double innerDeg) {
  return fmt::format("outer {} deg, inner {} deg", detail::formatNumber(outerDeg),
                     detail::formatNumber(innerDeg));
}

}  // namespace

std::optional<devices::AxisLimits> usableAngleRange(const analysis::BenchGeometry& geometry,
                                                    const UsableImageArea& area, Axis axis, double otherDeg) {
  // Start from the angle that images the star nearest the principal point on this line.
  const auto& p = geometry.params();
  const auto centre = geometry.anglesForImagePoint(p.principalXPx, p.principalYPx);
  if (!centre) return std::nullopt;
  const double start = axis == Axis::Outer ? centre->outerDeg : centre->innerDeg;
  if (!insideAt(geometry, area, axis, start, otherDeg)) return std::nullopt;
  // 45 deg either side is beyond any field this geometry accepts (60 deg off the boresight at most).
  constexpr double kReachDeg = 45.0;
  const double lo = edgeBetween(geometry, area, axis, otherDeg, start, start - kReachDeg);
  const double hi = edgeBetween(geometry, area, axis, otherDeg, start, start + kReachDeg);
  return devices::AxisLimits{lo, hi};
}

Status checkPlanOptics(const Plan& plan, const BenchConfig& bench) {
  auto geometry = benchGeometry(bench);
  if (!geometry) return fail(Errc::Config, "plan: the bench geometry: " + geometry.error().message);
  const UsableImageArea area = usableImageArea(bench);
  for (const auto& seq : plan.sequences) {
    for (const auto& pos : seq.positions) {
      const auto image = geometry->imagePoint(pos.outerDeg, pos.innerDeg);
      if (image && area.contains(*image)) continue;
      const std::string procedure =
          seq.procedureIndex >= 0 && seq.procedureIndex < static_cast<int>(plan.campaign.procedures.size())
              ? plan.campaign.procedures[static_cast<std::size_t>(seq.procedureIndex)].name
              : seq.name;
      const std::string where = fmt::format(
          "plan: procedure \"{}\" (sequence \"{}\") position {}{} ({})", procedure, seq.name, pos.ordinal,
          pos.role == PositionRole::Reference ? " (reference)" : "", axisAngles(pos.outerDeg, pos.innerDeg));
      // Blame the axis whose image coordinate leaves the area (x: outer, y: inner), x first.
      const bool xOff = !image || image->xPx < area.minXPx || image->xPx > area.maxXPx;
      const Axis axis = xOff ? Axis::Outer : Axis::Inner;
      const Axis other = xOff ? Axis::Inner : Axis::Outer;
      const double otherDeg = xOff ? pos.innerDeg : pos.outerDeg;
      const std::string imaged =
          image ? fmt::format("images the star at x = {:.1f} px, y = {:.1f} px", image->xPx, image->yPx)
                : std::string("images the star outside any field");
      const auto range = usableAngleRange(*geometry, area, axis, otherDeg);
      // Inward to the resolution, so that the range printed is one a plan can use as it reads.
      const std::string usable =
          range ? fmt::format(
                      "at {} {} deg the {} axis keeps it on the detector only within {:.4f} .. {:.4f} deg",
                      devices::axisName(other), detail::formatNumber(otherDeg), devices::axisName(axis),
                      std::ceil(range->minDeg / kTurntableResolutionDeg) * kTurntableResolutionDeg,
                      std::floor(range->maxDeg / kTurntableResolutionDeg) * kTurntableResolutionDeg)
                : fmt::format("at {} {} deg no {} angle keeps it on the detector", devices::axisName(other),
                              detail::formatNumber(otherDeg), devices::axisName(axis));
      return fail(Errc::Config,
                  fmt::format("{} {}: its {} px centroid window would leave the {} x {} px detector "
                              "(usable image centres x {:.0f} .. {:.0f} px, y {:.0f} .. {:.0f} px); {}",
                              where, imaged, area.windowPx, area.detectorPx, area.detectorPx, area.minXPx,
                              area.maxXPx, area.minYPx, area.maxYPx, usable));
    }
  }
  return {};
}

Result<std::vector<FieldCoverage>> fieldCoverage(const Plan& plan, const BenchConfig& bench) {
  auto geometry = benchGeometry(bench);
  if (!geometry) return tl::unexpected(geometry.error());
  std::vector<FieldCoverage> out;
  std::vector<int> started(plan.campaign.procedures.size() + 1, -1);  // the last slot: reference
  for (const auto& seq : plan.sequences) {
    for (const auto& pos : seq.positions) {
      const auto image = geometry->imagePoint(pos.outerDeg, pos.innerDeg);
      if (!image) return tl::unexpected(image.error());
      const bool reference = pos.role == PositionRole::Reference;
      const std::size_t slot = reference ? plan.campaign.procedures.size()
                                         : static_cast<std::size_t>(std::max(seq.procedureIndex, 0));
      if (slot >= started.size()) continue;
      if (started[slot] < 0) {
        started[slot] = static_cast<int>(out.size());
        FieldCoverage c;
        c.procedure = reference ? "reference" : plan.campaign.procedures[slot].name;
        c.minXPx = c.maxXPx = image->xPx;
        c.minYPx = c.maxYPx = image->yPx;
        c.minOuterDeg = c.maxOuterDeg = pos.outerDeg;
        c.minInnerDeg = c.maxInnerDeg = pos.innerDeg;
        out.push_back(c);
      }
      FieldCoverage& c = out[static_cast<std::size_t>(started[slot])];
      ++c.positions;
      c.minXPx = std::min(c.minXPx, image->xPx);
      c.maxXPx = std::max(c.maxXPx, image->xPx);
      c.minYPx = std::min(c.minYPx, image->yPx);
      c.maxYPx = std::max(c.maxYPx, image->yPx);
      c.minOuterDeg = std::min(c.minOuterDeg, pos.outerDeg);
      c.maxOuterDeg = std::max(c.maxOuterDeg, pos.outerDeg);
      c.minInnerDeg = std::min(c.minInnerDeg, pos.innerDeg);
      c.maxInnerDeg = std::max(c.maxInnerDeg, pos.innerDeg);
    }
  }
  return out;
}

std::string describeFieldCoverage(const Plan& plan, const BenchConfig& bench) {
  const auto coverage = fieldCoverage(plan, bench);
  if (!coverage) return fmt::format("Field coverage: not known ({})\n", coverage.error().message);
  const UsableImageArea area = usableImageArea(bench);
  std::string out = fmt::format(
      "Field coverage (usable image centres x {:.0f} .. {:.0f} px, y {:.0f} .. {:.0f} px for a {} px "
      "centroid window on the {} x {} px detector):\n",
      area.minXPx, area.maxXPx, area.minYPx, area.maxYPx, area.windowPx, area.detectorPx, area.detectorPx);
  for (const auto& c : *coverage) {
    out += fmt::format(
        "  {}: {} positions, x {:.1f} .. {:.1f} px, y {:.1f} .. {:.1f} px; outer {} .. {} deg, inner {} .. "
        "{} deg\n",
        c.procedure, c.positions, c.minXPx, c.maxXPx, c.minYPx, c.maxYPx, detail::formatNumber(c.minOuterDeg),
        detail::formatNumber(c.maxOuterDeg), detail::formatNumber(c.minInnerDeg),
        detail::formatNumber(c.maxInnerDeg));
  }
  return out;
}

}  // namespace sb::acq
