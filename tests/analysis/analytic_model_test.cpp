#include "analysis/analytic_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/centroid.h"
#include "analysis/pixel_model.h"

namespace sb::analysis {
namespace {

constexpr double kPi = std::numbers::pi;

PixelResponse response(SensitiveArea area, double ff) {
  auto r = PixelResponse::make(area, ff);
  EXPECT_TRUE(r.has_value());
  return *r;
}

// x_hat - x0 and y_hat - y0 by direct pixel integration and raw centre of gravity on a 21 x 21
// window centred on pixel (0, 0): the Gaussian is below 1e-30 of its peak at the window's edge.
CentroidErrorXY directError(double x0, double y0, double sigma, const PixelResponse& pr) {
  const PixelWindow window = PixelWindow::centred(0, 0, 21);
  std::vector<double> grey(static_cast<std::size_t>(window.pixelCount()));
  EXPECT_TRUE(renderSpot(Spot{x0, y0, sigma, 1000.0}, pr, window, grey).has_value());
  const Centroid c = centreOfGravity(ImageView{window.col0, window.row0, window.width, window.height, grey});
  EXPECT_TRUE(c.usable());
  return CentroidErrorXY{c.xPx - x0, c.yPx - y0};
}

TEST(SineModel, PaperFormulasForRightSide) {
  // A = H'(1) / (pi H(0)) with H(w) = exp(-2 (pi sigma w)^2) sin(pi w FF) / (pi w), hand-expanded.
  const double sigma = 0.5;
  const double ff = 0.8;
  const double g = std::exp(-2.0 * kPi * kPi * sigma * sigma);
  const double dh1 = g * (-4.0 * kPi * sigma * sigma * std::sin(kPi * ff) +
                          (kPi * ff * std::cos(kPi * ff) - std::sin(kPi * ff)) / kPi);
  const double expectedA = dh1 / (kPi * ff);
  auto m = sineModel(sigma, response(SensitiveArea::Right, ff));
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->amplitudePx, expectedA, 1e-15);
  EXPECT_LT(m->amplitudePx, 0.0);
  EXPECT_NEAR(m->phaseRad, -kPi * (1.0 - ff), 1e-15);
  EXPECT_NEAR(m->offsetPx, -(1.0 - ff) / 2.0, 1e-15);
  EXPECT_NEAR(m->amplitudePx, -0.007668, 5e-6);
}

TEST(SineModel, PhaseAndOffsetPerSide) {
  const double ff = 0.6;
  auto left = sineModel(0.5, response(SensitiveArea::Left, ff));
  auto right = sineModel(0.5, response(SensitiveArea::Right, ff));
  ASSERT_TRUE(left && right);
  EXPECT_NEAR(left->phaseRad, kPi * (1.0 - ff), 1e-15);
  EXPECT_NEAR(left->offsetPx, (1.0 - ff) / 2.0, 1e-15);
  EXPECT_DOUBLE_EQ(left->amplitudePx, right->amplitudePx);
  for (auto area : {SensitiveArea::Top, SensitiveArea::Bottom, SensitiveArea::CentredSquare}) {
    auto m = sineModel(0.5, response(area, ff));
    ASSERT_TRUE(m);
    EXPECT_DOUBLE_EQ(m->phaseRad, 0.0);
    EXPECT_DOUBLE_EQ(m->offsetPx, 0.0);
    EXPECT_LT(m->amplitudePx, 0.0);
  }
  // Top/Bottom leave x alone: the same x model as a full pixel.
  auto full = sineModel(0.5, PixelResponse::full());
  auto top = sineModel(0.5, response(SensitiveArea::Top, ff));
  EXPECT_NEAR(top->amplitudePx, full->amplitudePx, 1e-17);
  EXPECT_NEAR(full->amplitudePx, -std::exp(-2.0 * kPi * kPi * 0.25) / kPi, 1e-16);
  // ... and act along y as Right/Left act along x.
  auto topY = sineModel(0.5, response(SensitiveArea::Top, ff), Axis::Y);
  EXPECT_NEAR(topY->phaseRad, right->phaseRad, 1e-15);
  EXPECT_NEAR(topY->amplitudePx, right->amplitudePx, 1e-17);
}

TEST(SineModel, NormalisedIsTheSameCurve) {
  auto m = sineModel(0.5, response(SensitiveArea::Right, 0.8));
  ASSERT_TRUE(m);
  const SineModel n = m->normalised();
  EXPECT_GE(n.amplitudePx, 0.0);
  EXPECT_GT(n.phaseRad, -kPi);
  EXPECT_LE(n.phaseRad, kPi);
  for (int i = 0; i <= 50; ++i) EXPECT_NEAR(n.at(0.02 * i), m->at(0.02 * i), 1e-15);
  // The paper's Right, FF 0.8: phase -0.2 pi + pi = 0.8 pi.
  EXPECT_NEAR(n.phaseRad, 0.8 * kPi, 1e-12);
}

TEST(SineModel, RefusesBadSigma) {
  EXPECT_FALSE(sineModel(0.0, PixelResponse::full()));
  EXPECT_FALSE(sineModel(-1.0, PixelResponse::full()));
  EXPECT_FALSE(sineModel(std::nan(""), PixelResponse::full()));
  EXPECT_FALSE(exactCentroidError(0.1, 0.0, 0.0, PixelResponse::full()));
  EXPECT_FALSE(exactCentroidError(std::nan(""), 0.0, 0.5, PixelResponse::full()));
  EXPECT_FALSE(exactCentroidError(0.1, 0.0, 1e-7, PixelResponse::full()));
}

// The paper's Fig. 8 claim, as required: analytic (one harmonic, eq. 13) against direct pixel
// integration + centroiding, for every sigma x FF of Fig. 9/10 (Right side).
TEST(SineModel, AgreesWithDirectIntegrationRightSide) {
  double worst = 0.0;
  for (double sigma : {0.45, 0.50, 0.55}) {
    for (double ff : {1.0, 0.8, 0.6}) {
      const PixelResponse pr = response(ff == 1.0 ? SensitiveArea::Full : SensitiveArea::Right, ff);
      auto m = sineModel(sigma, pr);
      ASSERT_TRUE(m);
      for (int i = 0; i <= 50; ++i) {
        const double x0 = 0.02 * i;
        const double diff = std::fabs(m->at(x0) - directError(x0, 0.0, sigma, pr).dxPx);
        EXPECT_LT(diff, 5e-4) << "sigma " << sigma << " FF " << ff << " x0 " << x0;
        worst = std::max(worst, diff);
      }
    }
  }
  RecordProperty("worst_one_harmonic_difference_px", std::to_string(worst * 1e6) + "e-6");
}

TEST(ExactCentroidError, AgreesWithDirectIntegrationEverySide) {
  double worst = 0.0;
  for (auto area : {SensitiveArea::Full, SensitiveArea::Right, SensitiveArea::Left, SensitiveArea::Top,
                    SensitiveArea::Bottom, SensitiveArea::CentredSquare, SensitiveArea::LShape}) {
    for (double ff : {1.0, 0.8, 0.6, 0.3}) {
      if (area == SensitiveArea::Full && ff != 1.0) continue;
      const PixelResponse pr = response(area, ff);
      for (double sigma : {0.30, 0.45, 0.55, 1.2}) {
        for (int i = 0; i <= 50; i += 5) {
          const double x0 = 0.02 * i;
          const double y0 = 0.37 - 0.013 * i;  // y varies too: the L-shape couples x and y
          auto exact = exactCentroidError(x0, y0, sigma, pr);
          ASSERT_TRUE(exact);
          const CentroidErrorXY direct = directError(x0, y0, sigma, pr);
          EXPECT_NEAR(exact->dxPx, direct.dxPx, 1e-9) << toString(area) << " " << ff << " " << sigma;
          EXPECT_NEAR(exact->dyPx, direct.dyPx, 1e-9) << toString(area) << " " << ff << " " << sigma;
          worst =
              std::max({worst, std::fabs(exact->dxPx - direct.dxPx), std::fabs(exact->dyPx - direct.dyPx)});
        }
      }
    }
  }
  RecordProperty("worst_exact_difference_px", std::to_string(worst * 1e12) + "e-12");
}

TEST(ExactCentroidError, LShapeDependsOnY) {
  // The L is not separable: its x error at fixed x0 changes with y0, unlike a rectangle's.
  const PixelResponse l = response(SensitiveArea::LShape, 0.6);
  const PixelResponse r = response(SensitiveArea::Right, 0.6);
  auto l1 = exactCentroidError(0.2, 0.0, 0.45, l);
  auto l2 = exactCentroidError(0.2, 0.4, 0.45, l);
  auto r1 = exactCentroidError(0.2, 0.0, 0.45, r);
  auto r2 = exactCentroidError(0.2, 0.4, 0.45, r);
  ASSERT_TRUE(l1 && l2 && r1 && r2);
  EXPECT_GT(std::fabs(l1->dxPx - l2->dxPx), 1e-4);
  EXPECT_NEAR(r1->dxPx, r2->dxPx, 1e-15);
}

TEST(SineModel, LShapeOneHarmonicApproximatesExact) {
  // The L-shape's model comes from its x-marginal; the exact error averaged over y0 matches it.
  const PixelResponse l = response(SensitiveArea::LShape, 0.8);
  auto m = sineModel(0.5, l);
  ASSERT_TRUE(m);
  for (int i = 0; i < 50; i += 5) {
    const double x0 = 0.02 * i;
    double mean = 0.0;
    for (int j = 0; j < 20; ++j) mean += exactCentroidError(x0, j / 20.0, 0.5, l)->dxPx / 20.0;
    EXPECT_NEAR(m->at(x0), mean, 1e-3) << x0;
  }
}

}  // namespace
}  // namespace sb::analysis
