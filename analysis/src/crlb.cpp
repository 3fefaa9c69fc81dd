#include "analysis/crlb.h"

#include <cmath>
#include <numbers>
#include <string>

namespace sb::analysis {

namespace {

constexpr double kInvSqrt2 = 0.70710678118654752440;

double erfDifference(double a, double b) noexcept {
  if (a >= 0.0) return std::erfc(a) - std::erfc(b);
  if (b <= 0.0) return std::erfc(-b) - std::erfc(-a);
  return 2.0 - std::erfc(b) - std::erfc(-a);
}

}  // namespace

Result<Crlb> centroidCrlb(const CrlbSetup& setup, const PixelResponse& response, const PixelWindow& window) {
  if (!std::isfinite(setup.x0Px) || !std::isfinite(setup.y0Px))
    return fail(Errc::InvalidArgument, "CRLB: spot position must be finite");
  if (!std::isfinite(setup.sigmaPx) || !(setup.sigmaPx > 0.0))
    return fail(Errc::InvalidArgument, "CRLB: sigma must be > 0 px, got " + std::to_string(setup.sigmaPx));
  if (!std::isfinite(setup.signalElectrons) || !(setup.signalElectrons > 0.0))
    return fail(Errc::InvalidArgument,
                "CRLB: signal must be > 0 electrons, got " + std::to_string(setup.signalElectrons));
  if (!std::isfinite(setup.backgroundElectrons) || setup.backgroundElectrons < 0.0)
    return fail(Errc::InvalidArgument,
                "CRLB: background must be >= 0 electrons, got " + std::to_string(setup.backgroundElectrons));
  if (!std::isfinite(setup.readNoiseElectrons) || setup.readNoiseElectrons < 0.0)
    return fail(Errc::InvalidArgument,
                "CRLB: read noise must be >= 0 electrons, got " + std::to_string(setup.readNoiseElectrons));
  if (window.width < 1 || window.height < 1)
    return fail(Errc::InvalidArgument, "CRLB: window must be at least 1 x 1");

  const double sigma = setup.sigmaPx;
  const double scale = kInvSqrt2 / sigma;
  const double density = 1.0 / (std::sqrt(2.0 * std::numbers::pi) * sigma);
  auto gauss = [&](double t) { return density * std::exp(-0.5 * t * t / (sigma * sigma)); };
  const double floorVariance =
      setup.backgroundElectrons + setup.readNoiseElectrons * setup.readNoiseElectrons;

  Crlb out;
  for (int row = 0; row < window.height; ++row) {
    const double dy = static_cast<double>(window.row0 + row) - setup.y0Px;
    for (int col = 0; col < window.width; ++col) {
      const double dx = static_cast<double>(window.col0 + col) - setup.x0Px;
      double mu = 0.0;
      double dmuX = 0.0;
      double dmuY = 0.0;
      for (int j = 0; j < response.rectCount(); ++j) {
        const PixelRect& r = response.rects()[j];
        const double px = 0.5 * erfDifference((dx + r.x0) * scale, (dx + r.x1) * scale);
        const double py = 0.5 * erfDifference((dy + r.y0) * scale, (dy + r.y1) * scale);
        // d/dx0 of Int_{c+a}^{c+b} g(x - x0) dx = g(c + a - x0) - g(c + b - x0).
        const double dpx = gauss(dx + r.x0) - gauss(dx + r.x1);
        const double dpy = gauss(dy + r.y0) - gauss(dy + r.y1);
        mu += px * py;
        dmuX += dpx * py;
        dmuY += px * dpy;
      }
      mu *= setup.signalElectrons;
      dmuX *= setup.signalElectrons;
      dmuY *= setup.signalElectrons;
      out.collectedElectrons += mu;
      const double variance = mu + floorVariance;
      // A noise-free pixel with no signal carries no information (and its derivatives vanish).
      if (!(variance > 0.0)) continue;
      out.fisherXX += dmuX * dmuX / variance;
      out.fisherXY += dmuX * dmuY / variance;
      out.fisherYY += dmuY * dmuY / variance;
    }
  }
  const double det = out.fisherXX * out.fisherYY - out.fisherXY * out.fisherXY;
  if (!(det > 0.0) || !std::isfinite(det))
    return fail(Errc::NotUsable, "CRLB: the window carries no position information (singular Fisher matrix)");
  out.sigmaXPx = std::sqrt(out.fisherYY / det);
  out.sigmaYPx = std::sqrt(out.fisherXX / det);
  return out;
}

}  // namespace sb::analysis
