#include "analysis/scurve.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "analysis/statistics.h"

namespace sb::analysis {

std::string_view truthMethodName(TruthMethod method) {
  switch (method) {
    case TruthMethod::Optics:
      return "optics";
    case TruthMethod::LinearFit:
      return "linear";
    case TruthMethod::LinearJointFit:
      return "joint";
  }
  return "optics";
}

std::optional<TruthMethod> parseTruthMethod(std::string_view name) {
  for (const auto method : {TruthMethod::Optics, TruthMethod::LinearFit, TruthMethod::LinearJointFit})
    if (truthMethodName(method) == name) return method;
  return std::nullopt;
}

namespace {

Status checkScan(std::span<const ScanPosition> scan, const char* what) {
  const std::string name(what);
  if (scan.size() < 2)
    return fail(Errc::InvalidArgument,
                name + ": a scan needs at least two positions, got " + std::to_string(scan.size()));
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const ScanPosition& p = scan[i];
    const std::string where = name + ": position " + std::to_string(i);
    if (!std::isfinite(p.commandedDeg) || !std::isfinite(p.otherDeg))
      return fail(Errc::InvalidArgument, where + " has a non-finite angle");
    if (!std::isfinite(p.meanPx) || !std::isfinite(p.stdPx))
      return fail(Errc::InvalidArgument, where + " has a non-finite centroid mean or std");
    if (p.stdPx < 0.0) return fail(Errc::InvalidArgument, where + " has a negative std");
    if (p.count == 0) return fail(Errc::InvalidArgument, where + " has no samples (count 0)");
  }
  const bool rising = scan[1].commandedDeg > scan[0].commandedDeg;
  for (std::size_t i = 1; i < scan.size(); ++i) {
    const double d = scan[i].commandedDeg - scan[i - 1].commandedDeg;
    if (rising ? !(d > 0.0) : !(d < 0.0))
      return fail(Errc::InvalidArgument,
                  name + ": commanded angles are not strictly monotonic at position " + std::to_string(i));
  }
  return {};
}

void finish(ScurveExtraction& out) {
  std::vector<double> errors;
  errors.reserve(out.points.size());
  for (const ScurvePoint& p : out.points) errors.push_back(p.errorPx);
  const Summary s = *summarize(errors);  // >= 2 finite values, checked by the callers
  out.errorMeanPx = s.mean;
  out.errorStdPx = s.stdDev;
  out.errorPeakToPeakPx = s.peakToPeak;
  out.spanPx = std::abs(out.points.back().truePx - out.points.front().truePx);
  if (out.spanPx < 1.0) {
    out.usable = false;
    out.reason = "the scan spans " + std::to_string(out.spanPx) +
                 " px, less than one pixel: the S-curve's period is not covered";
  }
}

}  // namespace

Result<ScurveExtraction> extractScurveOptics(std::span<const ScanPosition> scan, ScanAxis axis,
                                             const BenchGeometry& geometry,
                                             std::optional<double> knownOffsetPx) {
  if (auto s = checkScan(scan, "extractScurveOptics"); !s) return tl::unexpected(s.error());
  if (knownOffsetPx && !std::isfinite(*knownOffsetPx))
    return fail(Errc::InvalidArgument, "extractScurveOptics: the known offset is not finite");
  ScurveExtraction out;
  out.method = TruthMethod::Optics;
  out.axis = axis;
  out.points.reserve(scan.size());
  double sumDiff = 0.0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const ScanPosition& p = scan[i];
    const auto image = axis == ScanAxis::Outer ? geometry.imagePoint(p.commandedDeg, p.otherDeg)
                                               : geometry.imagePoint(p.otherDeg, p.commandedDeg);
    if (!image)
      return fail(image.error().code,
                  "extractScurveOptics: position " + std::to_string(i) + ": " + image.error().message);
    const double predicted = axis == ScanAxis::Outer ? image->xPx : image->yPx;
    out.points.push_back(ScurvePoint{p.commandedDeg, predicted, p.meanPx, 0.0, p.stdPx, p.count});
    sumDiff += p.meanPx - predicted;
  }
  out.offsetEstimated = !knownOffsetPx.has_value();
  out.offsetPx = knownOffsetPx.value_or(sumDiff / static_cast<double>(scan.size()));
  for (ScurvePoint& p : out.points) {
    p.truePx += out.offsetPx;
    p.errorPx = p.measuredPx - p.truePx;
  }
  out.scalePxPerDeg = (out.points.back().truePx - out.points.front().truePx) /
                      (out.points.back().commandedDeg - out.points.front().commandedDeg);
  finish(out);
  return out;
}

namespace {

struct Line {
  double p0 = 0.0, p1 = 0.0;
};

// Centred least-squares line: angles differ by 1e-4 deg around up to tens of degrees, so
// subtracting the means first keeps the normal equations well conditioned. sxx > 0 because the
// angles are strictly monotonic (checked before).
template <class ValueOf>
Line fitLine(std::span<const ScanPosition> scan, ValueOf valueOf) {
  const double n = static_cast<double>(scan.size());
  double meanA = 0.0, meanM = 0.0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    meanA += scan[i].commandedDeg;
    meanM += valueOf(i);
  }
  meanA /= n;
  meanM /= n;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    sxx += (scan[i].commandedDeg - meanA) * (scan[i].commandedDeg - meanA);
    sxy += (scan[i].commandedDeg - meanA) * (valueOf(i) - meanM);
  }
  Line line;
  line.p1 = sxy / sxx;
  line.p0 = meanM - line.p1 * meanA;
  return line;
}

void applyLine(ScurveExtraction& out, std::span<const ScanPosition> scan, const Line& line) {
  out.scalePxPerDeg = line.p1;
  out.offsetPx = line.p0;
  out.points.clear();
  out.points.reserve(scan.size());
  for (const ScanPosition& p : scan) {
    const double truePx = line.p0 + line.p1 * p.commandedDeg;
    out.points.push_back(ScurvePoint{p.commandedDeg, truePx, p.meanPx, p.meanPx - truePx, p.stdPx, p.count});
  }
}

}  // namespace

Result<ScurveExtraction> extractScurveLinear(std::span<const ScanPosition> scan, ScanAxis axis) {
  if (auto s = checkScan(scan, "extractScurveLinear"); !s) return tl::unexpected(s.error());
  ScurveExtraction out;
  out.method = TruthMethod::LinearFit;
  out.axis = axis;
  out.offsetEstimated = true;
  applyLine(out, scan, fitLine(scan, [&](std::size_t i) { return scan[i].meanPx; }));
  finish(out);
  return out;
}

Result<ScurveExtraction> extractScurveLinearJoint(std::span<const ScanPosition> scan, ScanAxis axis,
                                                  int harmonics) {
  if (auto s = checkScan(scan, "extractScurveLinearJoint"); !s) return tl::unexpected(s.error());
  if (harmonics < 1 || harmonics > kMaxHarmonics)
    return fail(Errc::InvalidArgument,
                "extractScurveLinearJoint: harmonic count " + std::to_string(harmonics) + " is out of range");
  ScurveExtraction out;
  out.method = TruthMethod::LinearJointFit;
  out.axis = axis;
  out.offsetEstimated = true;
  applyLine(out, scan, fitLine(scan, [&](std::size_t i) { return scan[i].meanPx; }));
  std::vector<double> x(scan.size()), delta(scan.size());
  for (int round = 0; round < 100; ++round) {
    for (std::size_t i = 0; i < scan.size(); ++i) {
      x[i] = out.points[i].truePx - std::floor(out.points[i].truePx);
      delta[i] = out.points[i].errorPx;
    }
    auto periodic = fitHarmonics(x, delta, harmonics);
    if (!periodic)
      return fail(periodic.error().code, "extractScurveLinearJoint: " + periodic.error().message);
    // Only the periodic part is taken out before refitting the line: the constant is the line's.
    HarmonicModel model = periodic->model;
    model.offsetPx = 0.0;
    const Line line = fitLine(scan, [&](std::size_t i) { return scan[i].meanPx - model.valueAt(x[i]); });
    double moved = 0.0;
    for (std::size_t i = 0; i < scan.size(); ++i)
      moved = std::max(moved, std::abs(line.p0 + line.p1 * scan[i].commandedDeg - out.points[i].truePx));
    applyLine(out, scan, line);
    if (moved < 1e-10) {
      finish(out);
      return out;
    }
  }
  return fail(Errc::NotUsable, "extractScurveLinearJoint: line and S-curve did not settle in 100 rounds");
}

HarmonicModel ScurveFit::model() const {
  return harmonic ? harmonic->model : HarmonicModel::fromSine(sine.model);
}

Result<ScurveFit> fitScurve(const ScurveExtraction& extraction, const ScurveFitOptions& options) {
  const std::size_t n = extraction.points.size();
  std::vector<double> x(n), delta(n), weights;
  for (std::size_t i = 0; i < n; ++i) {
    const ScurvePoint& p = extraction.points[i];
    // The model has a one-pixel period; the fractional part keeps the arguments small.
    x[i] = p.truePx - std::floor(p.truePx);
    delta[i] = p.errorPx;
  }
  if (options.weighted) {
    weights.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const ScurvePoint& p = extraction.points[i];
      if (!(p.stdPx > 0.0) || p.count == 0)
        return fail(Errc::InvalidArgument,
                    "fitScurve: a weighted fit needs std > 0 and count > 0, position " + std::to_string(i) +
                        " has std " + std::to_string(p.stdPx));
      weights[i] = static_cast<double>(p.count) / (p.stdPx * p.stdPx);
    }
  }
  if (options.harmonics < 0 || options.harmonics > kMaxHarmonics)
    return fail(Errc::InvalidArgument,
                "fitScurve: harmonic count " + std::to_string(options.harmonics) + " is out of range");
  auto sine = fitSine(x, delta, weights);
  if (!sine) return fail(sine.error().code, "fitScurve: " + sine.error().message);
  ScurveFit out;
  out.method = extraction.method;
  out.sine = std::move(*sine);
  if (options.harmonics >= 1) {
    auto harmonic = fitHarmonics(x, delta, options.harmonics, weights);
    if (!harmonic) return fail(harmonic.error().code, "fitScurve: " + harmonic.error().message);
    out.harmonic = std::move(*harmonic);
  }
  if (extraction.method != TruthMethod::Optics) {
    out.note =
        "true position from a least-squares line: the line absorbs the S-curve's offset B, so phi is "
        "referred to "
        "the fitted position (phi_fit = phi - 2 pi B) and B_fit is about 0";
  } else if (extraction.offsetEstimated) {
    out.note =
        "true position from the optics plus the mean difference: that offset absorbs the S-curve's B, so phi "
        "is "
        "referred to the estimated position (phi_fit = phi - 2 pi B) and B_fit is about 0";
  } else {
    out.note =
        "true position from the optics with a known offset: phi and B are referred to the optics' position";
  }
  const FitQuality& q = out.harmonic ? out.harmonic->quality : out.sine.quality;
  if (!extraction.usable) {
    out.usable = false;
    out.reason = "extraction: " + extraction.reason;
  } else if (!q.usable) {
    out.usable = false;
    out.reason = q.reason;
  }
  return out;
}

}  // namespace sb::analysis
