#include "analysis/crlb.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analysis/pixel_model.h"

namespace sb::analysis {
namespace {

// Independent Fisher information by central finite differences of the pixel model's means.
double finiteDifferenceFisherXX(const CrlbSetup& s, const PixelResponse& pr, const PixelWindow& w) {
  const double h = 1e-5;
  std::vector<double> plus(static_cast<std::size_t>(w.pixelCount()));
  std::vector<double> minus(plus.size()), mid(plus.size());
  EXPECT_TRUE(renderSpotDirect(Spot{s.x0Px + h, s.y0Px, s.sigmaPx, s.signalElectrons}, pr, w, plus));
  EXPECT_TRUE(renderSpotDirect(Spot{s.x0Px - h, s.y0Px, s.sigmaPx, s.signalElectrons}, pr, w, minus));
  EXPECT_TRUE(renderSpotDirect(Spot{s.x0Px, s.y0Px, s.sigmaPx, s.signalElectrons}, pr, w, mid));
  double f = 0.0;
  for (std::size_t i = 0; i < mid.size(); ++i) {
    const double d = (plus[i] - minus[i]) / (2 * h);
    const double var = mid[i] + s.backgroundElectrons + s.readNoiseElectrons * s.readNoiseElectrons;
    if (var > 0.0) f += d * d / var;
  }
  return f;
}

TEST(Crlb, WellSampledShotNoiseLimitMatchesClosedForm) {
  // sigma 2 and 3 px on full pixels, 1e5 electrons, 61 x 61 window (>= 10 sigma each side).
  for (double sigma : {2.0, 3.0}) {
    const CrlbSetup s{0.23, -0.41, sigma, 1e5, 0.0, 0.0};
    auto c = centroidCrlb(s, PixelResponse::full(), PixelWindow::centred(0, 0, 61));
    ASSERT_TRUE(c) << c.error().message;
    const double closed = std::sqrt(sigma * sigma + 1.0 / 12.0) / std::sqrt(1e5);
    // Stated tolerance 1e-5 relative: the pixelated Fisher departs from the sigma^2 + 1/12 rule
    // at higher order in 1/sigma; measured -2.1e-8 at sigma 2, -8.5e-10 at sigma 3 (-4.3e-6 at 1).
    EXPECT_NEAR(c->sigmaXPx / closed, 1.0, 1e-5) << sigma;
    EXPECT_NEAR(c->sigmaYPx / closed, 1.0, 1e-5) << sigma;
    EXPECT_NEAR(c->collectedElectrons, 1e5, 1e-3);
  }
}

TEST(Crlb, AnalyticDerivativesMatchFiniteDifferences) {
  for (auto area :
       {SensitiveArea::Full, SensitiveArea::Right, SensitiveArea::LShape, SensitiveArea::CentredSquare}) {
    auto pr = PixelResponse::make(area, area == SensitiveArea::Full ? 1.0 : 0.7);
    ASSERT_TRUE(pr);
    const CrlbSetup s{10.31, 5.12, 0.5, 2000.0, 3.0, 2.5};
    const PixelWindow w = PixelWindow::centred(10, 5, 5);
    auto c = centroidCrlb(s, *pr, w);
    ASSERT_TRUE(c);
    EXPECT_NEAR(c->fisherXX / finiteDifferenceFisherXX(s, *pr, w), 1.0, 1e-6) << toString(area);
  }
}

TEST(Crlb, NoiseAndFewerPhotonsRaiseTheBound) {
  const PixelWindow w = PixelWindow::centred(0, 0, 7);
  auto pr = *PixelResponse::make(SensitiveArea::Right, 0.8);
  const double shot = centroidCrlb(CrlbSetup{0.1, 0.0, 0.5, 1e4, 0.0, 0.0}, pr, w)->sigmaXPx;
  const double withBackground = centroidCrlb(CrlbSetup{0.1, 0.0, 0.5, 1e4, 50.0, 0.0}, pr, w)->sigmaXPx;
  const double withRead = centroidCrlb(CrlbSetup{0.1, 0.0, 0.5, 1e4, 50.0, 10.0}, pr, w)->sigmaXPx;
  const double fewer = centroidCrlb(CrlbSetup{0.1, 0.0, 0.5, 2.5e3, 0.0, 0.0}, pr, w)->sigmaXPx;
  EXPECT_LT(shot, withBackground);
  EXPECT_LT(withBackground, withRead);
  // Shot-noise limited: 4x fewer photons, 2x the bound.
  EXPECT_NEAR(fewer / shot, 2.0, 1e-9);
}

TEST(Crlb, RefusesBadInput) {
  const PixelWindow w = PixelWindow::centred(0, 0, 5);
  const PixelResponse full = PixelResponse::full();
  EXPECT_FALSE(centroidCrlb(CrlbSetup{0, 0, 0.0, 1e3, 0, 0}, full, w));
  EXPECT_FALSE(centroidCrlb(CrlbSetup{0, 0, 0.5, 0.0, 0, 0}, full, w));
  EXPECT_FALSE(centroidCrlb(CrlbSetup{0, 0, 0.5, 1e3, -1.0, 0}, full, w));
  EXPECT_FALSE(centroidCrlb(CrlbSetup{0, 0, 0.5, 1e3, 0, std::nan("")}, full, w));
  EXPECT_FALSE(centroidCrlb(CrlbSetup{std::nan(""), 0, 0.5, 1e3, 0, 0}, full, w));
  EXPECT_FALSE(centroidCrlb(CrlbSetup{0, 0, 0.5, 1e3, 0, 0}, full, PixelWindow{0, 0, 0, 1}));
  // A 1 x 1 window at the spot centre: dmu/dx0 = 0, no position information.
  auto none = centroidCrlb(CrlbSetup{0, 0, 0.5, 1e3, 1.0, 0}, full, PixelWindow{0, 0, 1, 1});
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::NotUsable);
}

}  // namespace
}  // namespace sb::analysis
