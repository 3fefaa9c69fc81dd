#include "analysis/compensation.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "analysis/statistics.h"

namespace sb::analysis {

namespace {

Status checkModel(const HarmonicModel& model, const CompensationOptions& options, const char* what) {
  const std::string name(what);
  if (!(options.tolerancePx > 0.0) || !std::isfinite(options.tolerancePx))
    return fail(Errc::InvalidArgument, name + ": tolerance must be positive and finite");
  if (options.maxIterations < 1)
    return fail(Errc::InvalidArgument, name + ": maxIterations must be at least 1");
  if (model.cosPx.size() != model.sinPx.size())
    return fail(Errc::InvalidArgument, name + ": the model's cosine and sine coefficient counts differ");
  if (!std::isfinite(model.offsetPx))
    return fail(Errc::InvalidArgument, name + ": the model's offset is not finite");
  for (std::size_t k = 0; k < model.cosPx.size(); ++k) {
    if (!std::isfinite(model.cosPx[k]) || !std::isfinite(model.sinPx[k]))
      return fail(Errc::InvalidArgument, name + ": harmonic " + std::to_string(k + 1) + " is not finite");
  }
  const double slope = model.maxAbsSlope();
  if (!(slope < 1.0))
    return fail(Errc::NotUsable, name + ": the model's slope bound " + std::to_string(slope) +
                                     " is not below 1, so x = xm - delta(x) is not a contraction");
  return {};
}

CompensatedPoint iterate(const HarmonicModel& model, double measuredPx, const CompensationOptions& options) {
  CompensatedPoint out;
  double x = measuredPx;
  for (int it = 1; it <= options.maxIterations; ++it) {
    const double next = measuredPx - model.valueAt(x);
    const double step = std::abs(next - x);
    x = next;
    out.iterations = it;
    if (step <= options.tolerancePx) {
      out.converged = true;
      break;
    }
  }
  out.xPx = x;
  return out;
}

}  // namespace

Result<CompensatedPoint> compensate(const HarmonicModel& model, double measuredPx,
                                    const CompensationOptions& options) {
  if (auto s = checkModel(model, options, "compensate"); !s) return tl::unexpected(s.error());
  if (!std::isfinite(measuredPx))
    return fail(Errc::InvalidArgument, "compensate: the measured centroid is not finite");
  return iterate(model, measuredPx, options);
}

Result<CompensatedPoint> compensate(const SineModel& model, double measuredPx,
                                    const CompensationOptions& options) {
  return compensate(HarmonicModel::fromSine(model), measuredPx, options);
}

Result<std::vector<double>> compensateAll(const HarmonicModel& model, std::span<const double> measuredPx,
                                          const CompensationOptions& options) {
  if (auto s = checkModel(model, options, "compensateAll"); !s) return tl::unexpected(s.error());
  std::vector<double> out;
  out.reserve(measuredPx.size());
  for (std::size_t i = 0; i < measuredPx.size(); ++i) {
    if (!std::isfinite(measuredPx[i]))
      return fail(Errc::InvalidArgument,
                  "compensateAll: measured centroid " + std::to_string(i) + " is not finite");
    const CompensatedPoint p = iterate(model, measuredPx[i], options);
    if (!p.converged)
      return fail(Errc::NotUsable, "compensateAll: point " + std::to_string(i) + " did not converge in " +
                                       std::to_string(options.maxIterations) + " iterations");
    out.push_back(p.xPx);
  }
  return out;
}

Result<double> improvementPercent(double stdBeforePx, double stdAfterPx) {
  if (!std::isfinite(stdBeforePx) || !std::isfinite(stdAfterPx) || stdAfterPx < 0.0)
    return fail(Errc::InvalidArgument, "improvementPercent: stds must be finite and non-negative");
  if (!(stdBeforePx > 0.0))
    return fail(Errc::InvalidArgument, "improvementPercent: the std before compensation must be positive");
  return (stdBeforePx - stdAfterPx) / stdBeforePx * 100.0;
}

Result<CompensationReport> compensateScurve(const ScurveExtraction& extraction, const HarmonicModel& model,
                                            const CompensationOptions& options) {
  if (extraction.points.size() < 2)
    return fail(Errc::InvalidArgument, "compensateScurve: the extraction has fewer than two positions");
  if (auto s = checkModel(model, options, "compensateScurve"); !s) return tl::unexpected(s.error());
  CompensationReport out;
  std::vector<double> before;
  before.reserve(extraction.points.size());
  for (std::size_t i = 0; i < extraction.points.size(); ++i) {
    const ScurvePoint& p = extraction.points[i];
    if (!std::isfinite(p.measuredPx) || !std::isfinite(p.truePx))
      return fail(Errc::InvalidArgument,
                  "compensateScurve: position " + std::to_string(i) + " is not finite");
    const CompensatedPoint c = iterate(model, p.measuredPx, options);
    if (!c.converged)
      return fail(Errc::NotUsable, "compensateScurve: position " + std::to_string(i) +
                                       " did not converge in " + std::to_string(options.maxIterations) +
                                       " iterations");
    out.maxIterations = std::max(out.maxIterations, c.iterations);
    out.compensatedPx.push_back(c.xPx);
    out.residualErrorPx.push_back(c.xPx - p.truePx);
    before.push_back(p.errorPx);
  }
  out.stdBeforePx = *sampleStd(before);
  out.stdAfterPx = *sampleStd(out.residualErrorPx);
  auto improvement = improvementPercent(out.stdBeforePx, out.stdAfterPx);
  if (!improvement) return fail(Errc::NotUsable, "compensateScurve: " + improvement.error().message);
  out.improvementPercent = *improvement;
  return out;
}

}  // namespace sb::analysis
