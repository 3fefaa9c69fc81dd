#include "analysis/random_error_bound.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "analysis/crlb.h"

namespace sb::analysis {

PhotometricParams PhotometricParams::fromGrey(double signalGrey, double electronsPerGrey,
                                              double readNoiseGrey, double backgroundGrey, double sigmaPx) {
  PhotometricParams p;
  p.signalElectrons = signalGrey * electronsPerGrey;
  p.readNoiseElectrons = readNoiseGrey * electronsPerGrey;
  p.backgroundElectrons = backgroundGrey * electronsPerGrey;
  p.sigmaPx = sigmaPx;
  return p;
}

Status PhotometricParams::validate() const {
  const auto bad = [](const std::string& m) { return fail(Errc::InvalidArgument, "randomErrorBound: " + m); };
  if (!std::isfinite(signalElectrons) || signalElectrons <= 0.0) return bad("signal must be > 0 electrons");
  if (!std::isfinite(sigmaPx) || sigmaPx <= 0.0) return bad("sigma must be > 0 px");
  if (!std::isfinite(backgroundElectrons) || backgroundElectrons < 0.0) return bad("background must be >= 0");
  if (!std::isfinite(readNoiseElectrons) || readNoiseElectrons < 0.0) return bad("read noise must be >= 0");
  if (windowSidePx < 1 || windowSidePx % 2 == 0 || windowSidePx > 63)
    return bad("window side " + std::to_string(windowSidePx) + " must be odd, 1 .. 63");
  if (phaseSteps < 1 || phaseSteps > 64) return bad("phase steps must be 1 .. 64");
  return {};
}

Result<RandomErrorBound> randomErrorBound(const PhotometricParams& params) {
  if (auto s = params.validate(); !s) return tl::unexpected(s.error());
  const auto response = PixelResponse::make(params.area, params.fillFactor);
  if (!response) return fail(response.error().code, "randomErrorBound: " + response.error().message);
  const PixelWindow window = PixelWindow::centred(0, 0, params.windowSidePx);
  RandomErrorBound out;
  out.minXPx = out.minYPx = 1e300;
  double sx = 0.0, sy = 0.0;
  const int n = params.phaseSteps;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      // Cell centres of the lattice over [-0.5, 0.5) x [-0.5, 0.5) about pixel (0, 0).
      CrlbSetup setup;
      setup.x0Px = -0.5 + (i + 0.5) / n;
      setup.y0Px = -0.5 + (j + 0.5) / n;
      setup.sigmaPx = params.sigmaPx;
      setup.signalElectrons = params.signalElectrons;
      setup.backgroundElectrons = params.backgroundElectrons;
      setup.readNoiseElectrons = params.readNoiseElectrons;
      const auto c = centroidCrlb(setup, *response, window);
      if (!c) return tl::unexpected(c.error());
      sx += c->sigmaXPx;
      sy += c->sigmaYPx;
      out.minXPx = std::min(out.minXPx, c->sigmaXPx);
      out.maxXPx = std::max(out.maxXPx, c->sigmaXPx);
      out.minYPx = std::min(out.minYPx, c->sigmaYPx);
      out.maxYPx = std::max(out.maxYPx, c->sigmaYPx);
    }
  }
  out.positions = n * n;
  out.meanXPx = sx / out.positions;
  out.meanYPx = sy / out.positions;
  return out;
}

Result<RandomErrorVsBound> compareWithBound(double measuredXPx, double measuredYPx,
                                            const RandomErrorBound& bound) {
  if (!std::isfinite(measuredXPx) || !std::isfinite(measuredYPx) || measuredXPx < 0.0 || measuredYPx < 0.0)
    return fail(Errc::InvalidArgument, "compareWithBound: measured random errors must be finite and >= 0");
  if (!(bound.meanXPx > 0.0) || !(bound.meanYPx > 0.0) || !std::isfinite(bound.meanXPx) ||
      !std::isfinite(bound.meanYPx))
    return fail(Errc::InvalidArgument, "compareWithBound: the bound must be positive and finite");
  return RandomErrorVsBound{measuredXPx,
                            measuredYPx,
                            bound.meanXPx,
                            bound.meanYPx,
                            measuredXPx / bound.meanXPx,
                            measuredYPx / bound.meanYPx};
}

}  // namespace sb::analysis
