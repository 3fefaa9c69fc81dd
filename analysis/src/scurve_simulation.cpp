#include "analysis/scurve_simulation.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "analysis/random.h"

namespace sb::analysis {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kMaxWindow = 1001;

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Odd side such that the window's nearest edge is at least 9 sigma + 1 px from the spot: the
// Gaussian's tail beyond 9 sigma is below 1e-18 of the energy.
int automaticWindow(double sigmaPx) {
  const int half = static_cast<int>(std::ceil(9.0 * sigmaPx)) + 2;
  return 2 * half + 1;
}

}  // namespace

Status ScurveOptions::validate() const {
  if (!std::isfinite(sigmaPx) || !(sigmaPx > 0.0))
    return fail(Errc::InvalidArgument, "--sigma must be > 0, got " + number(sigmaPx));
  if (sigmaPx > 50.0) return fail(Errc::InvalidArgument, "--sigma must be <= 50 px, got " + number(sigmaPx));
  if (!std::isfinite(fillFactor) || !(fillFactor > 0.0) || fillFactor > 1.0)
    return fail(Errc::InvalidArgument, "--fill-factor must be in (0, 1], got " + number(fillFactor));
  if (side == SensitiveArea::Full && fillFactor != 1.0)
    return fail(Errc::InvalidArgument, "--fill-factor must be 1 for --side full, got " + number(fillFactor));
  if (windowSize != 0 && (windowSize < 1 || windowSize % 2 == 0 || windowSize > kMaxWindow))
    return fail(Errc::InvalidArgument, "--window must be odd, >= 1 and <= " + std::to_string(kMaxWindow) +
                                           " (or 0 for automatic), got " + std::to_string(windowSize));
  if (energy && (!std::isfinite(*energy) || !(*energy > 0.0)))
    return fail(Errc::InvalidArgument, "--energy must be > 0, got " + number(*energy));
  if (!std::isfinite(y0Px) || std::fabs(y0Px) > 1e6)
    return fail(Errc::InvalidArgument, "--y0 must be finite, got " + number(y0Px));
  const auto needsEnergy = [&](const char* name) {
    return fail(Errc::InvalidArgument, std::string(name) + " needs --energy (grey levels are absolute)");
  };
  if (threshold) {
    if (!std::isfinite(*threshold))
      return fail(Errc::InvalidArgument, "--threshold must be finite, got " + number(*threshold));
    if (!energy) return needsEnergy("--threshold");
  }
  if (!std::isfinite(backgroundGrey))
    return fail(Errc::InvalidArgument, "--background must be finite, got " + number(backgroundGrey));
  if (backgroundGrey != 0.0 && !energy) return needsEnergy("--background");
  if (!std::isfinite(noiseStdGrey) || noiseStdGrey < 0.0)
    return fail(Errc::InvalidArgument, "--noise-std must be >= 0, got " + number(noiseStdGrey));
  if (noiseStdGrey > 0.0 && !energy) return needsEnergy("--noise-std");
  if (fullWellGrey) {
    if (!std::isfinite(*fullWellGrey) || !(*fullWellGrey > 0.0))
      return fail(Errc::InvalidArgument, "--full-well must be > 0, got " + number(*fullWellGrey));
    if (!energy) return needsEnergy("--full-well");
  }
  if (quantise && !energy) return needsEnergy("--quantise");
  if (convention == ThresholdConvention::Subtract && !threshold)
    return fail(Errc::InvalidArgument, "--convention subtract needs --threshold");
  return {};
}

Result<ScurveResult> simulateScurve(const ScurveOptions& options) {
  if (auto ok = options.validate(); !ok) return tl::unexpected(ok.error());
  auto response = PixelResponse::make(options.side, options.fillFactor);
  if (!response) return tl::unexpected(response.error());
  auto model = sineModel(options.sigmaPx, *response);
  if (!model) return tl::unexpected(model.error());

  ScurveResult out;
  out.model = *model;
  out.normalised = model->normalised();
  out.windowSize = options.windowSize != 0 ? options.windowSize : automaticWindow(options.sigmaPx);
  const int side = out.windowSize;
  std::vector<double> grey(static_cast<std::size_t>(side) * static_cast<std::size_t>(side));

  DetectorEffects effects;
  effects.backgroundGrey = options.backgroundGrey;
  effects.noiseStdGrey = options.noiseStdGrey;
  effects.fullWellGrey = options.fullWellGrey.value_or(0.0);
  effects.quantise = options.quantise;
  Random random(options.seed);
  const CogOptions cog{options.threshold.value_or(std::numeric_limits<double>::lowest()), options.convention};
  // Without an absolute energy the curve is scale-free; 1 keeps grey levels of order one.
  const double energy = options.energy.value_or(1.0);

  out.points.reserve(kScurvePoints);
  for (int i = 0; i < kScurvePoints; ++i) {
    ModelScurvePoint p;
    p.x0Px = kScurveStepPx * i;
    p.analyticPx = model->at(p.x0Px);
    const int col = static_cast<int>(std::floor(p.x0Px + 0.5));
    const int row = static_cast<int>(std::floor(options.y0Px + 0.5));
    const PixelWindow window = PixelWindow::centred(col, row, side);
    const Spot spot{p.x0Px, options.y0Px, options.sigmaPx, energy};
    if (auto ok = renderSpot(spot, *response, window, grey); !ok) return tl::unexpected(ok.error());
    if (auto ok = applyDetector(effects, random, grey); !ok) return tl::unexpected(ok.error());
    const Centroid c =
        centreOfGravity(ImageView{window.col0, window.row0, window.width, window.height, grey}, cog);
    p.status = c.status;
    p.usable = c.usable();
    if (p.usable) {
      p.integratedPx = c.xPx - p.x0Px;
      out.maxAbsDifferencePx = std::max(out.maxAbsDifferencePx, std::fabs(p.integratedPx - p.analyticPx));
    } else {
      ++out.unusablePoints;
      out.notes.push_back("x0 = " + number(p.x0Px) + ": " + std::string(describe(c.status)));
    }
    out.points.push_back(p);
  }
  if (options.threshold)
    out.notes.push_back("the analytic model ignores the threshold; expect large differences");
  if (options.fullWellGrey)
    out.notes.push_back("the analytic model ignores saturation; expect large differences");
  return out;
}

Result<Harmonic> harmonic(std::span<const double> curve, int k) {
  const std::size_t n = curve.size();
  if (k < 1 || n < static_cast<std::size_t>(2 * k + 1))
    return fail(Errc::InvalidArgument, "harmonic " + std::to_string(k) + " needs at least " +
                                           std::to_string(2 * k + 1) + " samples, got " + std::to_string(n));
  double c = 0.0;
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(curve[i]))
      return fail(Errc::InvalidArgument, "harmonic: sample " + std::to_string(i) + " is not finite");
    const double angle = 2.0 * kPi * k * static_cast<double>(i) / static_cast<double>(n);
    c += curve[i] * std::cos(angle);
    s += curve[i] * std::sin(angle);
  }
  c *= 2.0 / static_cast<double>(n);
  s *= 2.0 / static_cast<double>(n);
  // s sin + c cos = a sin(angle + phase).
  return Harmonic{std::hypot(s, c), std::atan2(c, s)};
}

std::vector<double> integratedPeriod(const ScurveResult& result) {
  std::vector<double> values;
  const std::size_t n = std::min<std::size_t>(result.points.size(), kScurvePoints - 1);
  values.reserve(n);
  for (std::size_t i = 0; i < n; ++i) values.push_back(result.points[i].integratedPx);
  return values;
}

}  // namespace sb::analysis
