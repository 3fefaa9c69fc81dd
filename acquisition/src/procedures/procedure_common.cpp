#include "procedure_common.h"

#include <fmt/format.h>

#include <cmath>

#include "../plan_builder.h"

namespace sb::acq::detail {

namespace {

std::string limitsText(const AxisConfig& axis, devices::Axis which) {
  return fmt::format("the {} axis limits {} .. {} deg", devices::axisName(which),
                     formatNumber(axis.limits.minDeg), formatNumber(axis.limits.maxDeg));
}

// The image distance (px, along the scanned axis) between a scan's first and last position, as
// the analysis' optics truth will predict it; nullopt when the geometry cannot say.
std::optional<double> scanSpanPx(const analysis::BenchGeometry& geometry, devices::Axis axis, double firstDeg,
                                 double lastDeg, double otherDeg) {
  const bool outer = axis == devices::Axis::Outer;
  const auto a = outer ? geometry.imagePoint(firstDeg, otherDeg) : geometry.imagePoint(otherDeg, firstDeg);
  const auto b = outer ? geometry.imagePoint(lastDeg, otherDeg) : geometry.imagePoint(otherDeg, lastDeg);
  if (!a || !b) return std::nullopt;
  return std::fabs(outer ? b->xPx - a->xPx : b->yPx - a->yPx);
}

}  // namespace

bool checkAngle(TableReader& r, std::string_view key, double deg, devices::Axis which,
                const BenchConfig& bench, const std::string& what) {
  const AxisConfig& axis = bench.turntable.axis(which);
  if (axis.limits.contains(deg)) return true;
  if (what.empty())
    r.bad(key, "is outside " + limitsText(axis, which));
  else
    r.bad(key, "puts " + what + " at " + formatNumber(deg) + " deg, outside " + limitsText(axis, which));
  return false;
}

bool checkStep(TableReader& r, std::string_view key, double stepDeg) {
  if (stepDeg <= 0.0) {
    r.bad(key, "must be > 0 deg");
    return false;
  }
  if (stepDeg < kTurntableResolutionDeg * (1.0 - 1e-9)) {
    r.bad(key, "is below the turntable resolution " + formatNumber(kTurntableResolutionDeg) + " deg");
    return false;
  }
  const double steps = stepDeg / kTurntableResolutionDeg;
  if (std::fabs(steps - std::round(steps)) > 1e-6) {
    r.bad(key,
          "is not a multiple of the turntable resolution " + formatNumber(kTurntableResolutionDeg) + " deg");
    return false;
  }
  return true;
}

void checkApproach(TableReader& r, const ProcedureSettings& settings, double firstDeg, devices::Axis which,
                   const BenchConfig& bench) {
  if (settings.approach == Approach::Direct) return;
  const double sign = settings.approach == Approach::Positive ? -1.0 : 1.0;
  const char* key = r.has("overshoot_deg") ? "overshoot_deg" : "approach";
  checkAngle(r, key, firstDeg + sign * settings.overshootDeg, which, bench, "the approach point");
}

void checkRectangleApproach(TableReader& r, const ProcedureSettings& settings,
                            const devices::AxisLimits& outer, const devices::AxisLimits& inner,
                            const BenchConfig& bench) {
  if (settings.approach == Approach::Direct) return;
  const bool positive = settings.approach == Approach::Positive;
  checkApproach(r, settings, positive ? outer.minDeg : outer.maxDeg, devices::Axis::Outer, bench);
  checkApproach(r, settings, positive ? inner.minDeg : inner.maxDeg, devices::Axis::Inner, bench);
}

void readSpan(TableReader& r, const char* axisName, devices::Axis which, devices::AxisLimits& out,
              const BenchConfig& bench, bool allowEqual) {
  const std::string minKey = std::string(axisName) + "_min_deg";
  const std::string maxKey = std::string(axisName) + "_max_deg";
  const auto lo = r.number(minKey);
  const auto hi = r.number(maxKey);
  if (!lo && !r.has(minKey)) r.missing(minKey, "deg");
  if (!hi && !r.has(maxKey)) r.missing(maxKey, "deg");
  if (!lo || !hi) return;
  bool ok = checkAngle(r, minKey, *lo, which, bench);
  ok = checkAngle(r, maxKey, *hi, which, bench) && ok;
  if (allowEqual ? *hi < *lo : *hi <= *lo) {
    r.bad(maxKey,
          std::string("must be ") + (allowEqual ? ">=" : ">") + " " + minKey + " = " + formatNumber(*lo));
    ok = false;
  }
  if (ok) out = devices::AxisLimits{*lo, *hi};
}

devices::Axis otherAxis(devices::Axis axis) {
  return axis == devices::Axis::Outer ? devices::Axis::Inner : devices::Axis::Outer;
}

ScanLineRead readScanLine(TableReader& r, ScanLine& scan, bool axisRequired, const BenchConfig& bench) {
  if (r.has("axis"))
    r.choice("axis", scan.axis, {{"outer", devices::Axis::Outer}, {"inner", devices::Axis::Inner}});
  else if (axisRequired)
    r.missing("axis", "\"outer\" or \"inner\": the scanned axis");
  r.read("start_deg", scan.startDeg, Range{-360.0, 360.0}, "deg");
  if (const auto step = r.number("step_deg")) {
    if (checkStep(r, "step_deg", *step)) scan.stepDeg = *step;
  }
  r.read("count", scan.count, Range{2.0, kMaxPositions}, "positions");
  ScanLineRead read;
  read.spanDeg = scan.stepDeg * (scan.count - 1);
  // The key to blame for a last position outside the limits: the one the user wrote.
  read.extentKey = r.has("count") ? "count" : r.has("step_deg") ? "step_deg" : "start_deg";
  if (auto geometry = benchGeometry(bench)) read.geometry = std::move(*geometry);
  return read;
}

void checkScanSpan(TableReader& r, const ProcedureSettings& settings, const ScanLine& scan,
                   const ScanLineRead& read, double firstDeg, double otherDeg, const std::string& where) {
  if (!settings.analyse || !read.geometry) return;
  const auto spanPx = scanSpanPx(*read.geometry, scan.axis, firstDeg, firstDeg + read.spanDeg, otherDeg);
  if (!spanPx || *spanPx >= 1.0) return;
  r.bad(read.extentKey,
        fmt::format("makes the scan of \"{}\"{} span {:.3f} px ({} deg x {} steps), less than the one "
                    "pixel an S-curve analysis needs: lengthen the scan or set analyse = false",
                    shorten(settings.name), where, *spanPx, formatNumber(scan.stepDeg), scan.count - 1));
}

}  // namespace sb::acq::detail

namespace sb::acq::detail {

void addScanSequence(PlanBuilder& plan, const ProcedureSettings& settings, const ScanLine& scan,
                     std::string name, double outerBase, double innerBase, nlohmann::json parameters) {
  const bool outerScanned = scan.axis == devices::Axis::Outer;
  if (!settings.analyse) parameters["analyse"] = false;
  parameters["axis"] = devices::axisName(scan.axis);
  parameters["start_deg"] = outerScanned ? outerBase : innerBase;
  parameters["step_deg"] = scan.stepDeg;
  parameters["count"] = scan.count;
  parameters["hold_deg"] = outerScanned ? innerBase : outerBase;
  plan.beginSequence(std::move(name), scan.axis, parameters);
  const double offset = approachOffset(settings.approach, settings.overshootDeg);
  for (int i = 0; i < scan.count; ++i) {
    const double d = scan.stepDeg * i;  // from the start, not accumulated: no drift of rounding
    const double outer = outerScanned ? outerBase + d : outerBase;
    const double inner = outerScanned ? innerBase : innerBase + d;
    std::optional<double> ao;
    std::optional<double> ai;
    if (settings.approach != Approach::Direct) {
      (outerScanned ? ao : ai) = (outerScanned ? outer : inner) + offset;
    }
    plan.addMeasurement(i, outer, inner, ao, ai, settings.samples);
  }
}

}  // namespace sb::acq::detail
