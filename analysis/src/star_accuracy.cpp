#include "analysis/star_accuracy.h"

#include <array>
#include <cmath>
#include <numbers>
#include <string>

namespace sb::analysis {

namespace {

constexpr double kRadToArcsec = 180.0 / std::numbers::pi * 3600.0;

// Normalised undistorted image coordinates of a detector point under the geometry's intrinsics.
Result<std::array<double, 2>> normalised(const BenchGeometryParams& p, double xPx, double yPx) {
  return p.distortion.undistort((xPx - p.principalXPx) / p.focalPx, (yPx - p.principalYPx) / p.focalPx);
}

double angleBetween(const std::array<double, 2>& a, const std::array<double, 2>& b) {
  // Both as (xn, yn, 1); atan2(|a x b|, a . b) stays accurate for tiny angles.
  const double cx = a[1] - b[1];
  const double cy = b[0] - a[0];
  const double cz = a[0] * b[1] - a[1] * b[0];
  const double dot = a[0] * b[0] + a[1] * b[1] + 1.0;
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), dot);
}

}  // namespace

Result<SingleStarAccuracy> singleStarAccuracy(std::span<const GridRecord> records,
                                              const BenchGeometry& geometry) {
  SingleStarAccuracy out;
  out.perPosition.assign(records.size(), AngleComponents{});
  out.present.assign(records.size(), false);
  double sx = 0.0, sy = 0.0, st = 0.0;
  const BenchGeometryParams& p = geometry.params();
  for (std::size_t i = 0; i < records.size(); ++i) {
    const GridRecord& r = records[i];
    const std::string where = "singleStarAccuracy: record " + std::to_string(i);
    if (!std::isfinite(r.outerDeg) || !std::isfinite(r.innerDeg))
      return fail(Errc::InvalidArgument, where + ": commanded angles are not finite");
    if (r.count == 0) continue;
    if (!std::isfinite(r.xPx) || !std::isfinite(r.yPx))
      return fail(Errc::InvalidArgument, where + ": centroid is not finite");
    const auto reference = geometry.imagePoint(r.outerDeg, r.innerDeg);
    if (!reference) return fail(reference.error().code, where + ": " + reference.error().message);
    const auto m = normalised(p, r.xPx, r.yPx);
    if (!m) return fail(m.error().code, where + ": " + m.error().message);
    const auto ref = normalised(p, reference->xPx, reference->yPx);
    if (!ref) return fail(ref.error().code, where + ": " + ref.error().message);
    AngleComponents e;
    e.xArcsec = (std::atan((*m)[0]) - std::atan((*ref)[0])) * kRadToArcsec;
    e.yArcsec = (std::atan((*m)[1]) - std::atan((*ref)[1])) * kRadToArcsec;
    e.totalArcsec = angleBetween(*m, *ref) * kRadToArcsec;
    out.perPosition[i] = e;
    out.present[i] = true;
    sx += e.xArcsec * e.xArcsec;
    sy += e.yArcsec * e.yArcsec;
    st += e.totalArcsec * e.totalArcsec;
    ++out.positions;
  }
  if (out.positions == 0)
    return fail(Errc::InvalidArgument, "singleStarAccuracy: no position has a centroid");
  const double n = static_cast<double>(out.positions);
  out.rms = AngleComponents{std::sqrt(sx / n), std::sqrt(sy / n), std::sqrt(st / n)};
  return out;
}

Result<ImagePoint> compensateCentroid(const HarmonicModel& xModel, const HarmonicModel& yModel,
                                      ImagePoint measured, const CompensationOptions& options) {
  const auto x = compensate(xModel, measured.xPx, options);
  if (!x) return fail(x.error().code, "compensateCentroid: x model: " + x.error().message);
  const auto y = compensate(yModel, measured.yPx, options);
  if (!y) return fail(y.error().code, "compensateCentroid: y model: " + y.error().message);
  if (!x->converged || !y->converged)
    return fail(Errc::NotUsable, "compensateCentroid: the fixed point did not converge in " +
                                     std::to_string(options.maxIterations) + " iterations");
  return ImagePoint{x->xPx, y->xPx};
}

Result<std::vector<GridRecord>> compensateGrid(std::span<const GridRecord> records,
                                               const HarmonicModel& xModel, const HarmonicModel& yModel,
                                               const CompensationOptions& options) {
  std::vector<GridRecord> out(records.begin(), records.end());
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i].count == 0) continue;
    const auto c = compensateCentroid(xModel, yModel, ImagePoint{out[i].xPx, out[i].yPx}, options);
    if (!c)
      return fail(c.error().code, "compensateGrid: record " + std::to_string(i) + ": " + c.error().message);
    out[i].xPx = c->xPx;
    out[i].yPx = c->yPx;
  }
  return out;
}

namespace {

Result<CalibrationAssessment> assess(std::span<const GridRecord> records, const CalibrationOptions& options) {
  auto calibration = calibrate(records, options);
  if (!calibration) return tl::unexpected(calibration.error());
  CalibrationAssessment out{std::move(*calibration), std::nullopt};
  if (!out.calibration.usable) return out;
  auto geometry = BenchGeometry::create(out.calibration.params);
  if (!geometry) {
    out.calibration.usable = false;
    out.calibration.reason = "the fitted geometry is not valid: " + geometry.error().message;
    return out;
  }
  auto accuracy = singleStarAccuracy(records, *geometry);
  if (!accuracy) {
    out.calibration.usable = false;
    out.calibration.reason = "the accuracy could not be computed: " + accuracy.error().message;
    return out;
  }
  out.accuracy = std::move(*accuracy);
  return out;
}

double improvement(double before, double after) {
  return before > 0.0 ? (before - after) / before * 100.0 : 0.0;
}

}  // namespace

Result<CalibrationBeforeAfter> calibrateBeforeAfter(std::span<const GridRecord> records,
                                                    const CalibrationOptions& options,
                                                    const std::optional<ScurveModels>& models,
                                                    const CompensationOptions& compensation) {
  CalibrationBeforeAfter out;
  auto before = assess(records, options);
  if (!before) return tl::unexpected(before.error());
  out.before = std::move(*before);
  if (!models) return out;
  auto compensated = compensateGrid(records, models->x, models->y, compensation);
  if (!compensated) return tl::unexpected(compensated.error());
  auto after = assess(*compensated, options);
  if (!after) return tl::unexpected(after.error());
  out.after = std::move(*after);
  if (out.before.accuracy && out.after->accuracy) {
    const AngleComponents& b = out.before.accuracy->rms;
    const AngleComponents& a = out.after->accuracy->rms;
    out.improvementPct = AngleComponents{improvement(b.xArcsec, a.xArcsec), improvement(b.yArcsec, a.yArcsec),
                                         improvement(b.totalArcsec, a.totalArcsec)};
  }
  return out;
}

}  // namespace sb::analysis
