#include "analysis/pixel_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

namespace sb::analysis {
namespace {

PixelResponse response(SensitiveArea area, double ff) {
  auto r = PixelResponse::make(area, ff);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  return *r;
}

double phi(double t) {
  return 0.5 * std::erfc(-t / std::sqrt(2.0));
}  // standard normal CDF

std::vector<double> render(const Spot& s, const PixelResponse& pr, const PixelWindow& w) {
  std::vector<double> grey(static_cast<std::size_t>(w.pixelCount()));
  EXPECT_TRUE(renderSpot(s, pr, w, grey).has_value());
  return grey;
}

TEST(PixelResponse, FactoryValidatesFillFactor) {
  EXPECT_FALSE(PixelResponse::make(SensitiveArea::Right, 0.0));
  EXPECT_FALSE(PixelResponse::make(SensitiveArea::Right, -0.2));
  EXPECT_FALSE(PixelResponse::make(SensitiveArea::Right, 1.01));
  EXPECT_FALSE(PixelResponse::make(SensitiveArea::Right, std::nan("")));
  EXPECT_FALSE(PixelResponse::make(SensitiveArea::Full, 0.8));
  auto bad = PixelResponse::make(SensitiveArea::Left, 2.0);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, Errc::InvalidArgument);
  EXPECT_NE(bad.error().message.find("fill factor"), std::string::npos);
  EXPECT_TRUE(PixelResponse::make(SensitiveArea::Right, 1.0));
}

TEST(PixelResponse, GeometryOfEverySide) {
  const double ff = 0.64;
  auto right = response(SensitiveArea::Right, ff).rects()[0];
  EXPECT_DOUBLE_EQ(right.x0, 0.5 - ff);
  EXPECT_DOUBLE_EQ(right.x1, 0.5);
  EXPECT_DOUBLE_EQ(right.y1 - right.y0, 1.0);
  auto left = response(SensitiveArea::Left, ff).rects()[0];
  EXPECT_DOUBLE_EQ(left.x0, -0.5);
  EXPECT_DOUBLE_EQ(left.x1, -0.5 + ff);
  auto top = response(SensitiveArea::Top, ff).rects()[0];
  EXPECT_DOUBLE_EQ(top.y0, 0.5 - ff);
  EXPECT_DOUBLE_EQ(top.x1 - top.x0, 1.0);
  auto bottom = response(SensitiveArea::Bottom, ff).rects()[0];
  EXPECT_DOUBLE_EQ(bottom.y1, -0.5 + ff);
  auto square = response(SensitiveArea::CentredSquare, ff).rects()[0];
  EXPECT_DOUBLE_EQ(square.x0, -0.4);
  EXPECT_DOUBLE_EQ(square.y1, 0.4);
  // L: strips of width w = 1 - sqrt(1 - 0.64) = 0.4, total area 0.64.
  const PixelResponse l = response(SensitiveArea::LShape, ff);
  ASSERT_EQ(l.rectCount(), 2);
  double area = 0.0;
  for (int j = 0; j < 2; ++j) {
    const auto& r = l.rects()[j];
    area += (r.x1 - r.x0) * (r.y1 - r.y0);
  }
  EXPECT_NEAR(area, ff, 1e-15);
  EXPECT_NEAR(l.rects()[0].y1, -0.1, 1e-15);
  EXPECT_NEAR(l.rects()[1].x1, -0.1, 1e-15);
}

TEST(PixelResponse, ParsesNames) {
  EXPECT_EQ(*parseSensitiveArea("right"), SensitiveArea::Right);
  EXPECT_EQ(*parseSensitiveArea("l-shape"), SensitiveArea::LShape);
  EXPECT_EQ(*parseSensitiveArea("square"), SensitiveArea::CentredSquare);
  EXPECT_FALSE(parseSensitiveArea("diagonal"));
}

TEST(RenderSpot, CentredSpotOnFullPixelsHandComputed) {
  // Centre pixel of a spot at a pixel centre: (Phi(0.5/s) - Phi(-0.5/s))^2 of the energy.
  const double sigma = 0.5;
  const auto grey =
      render(Spot{0.0, 0.0, sigma, 1000.0}, PixelResponse::full(), PixelWindow::centred(0, 0, 3));
  const double centre = phi(0.5 / sigma) - phi(-0.5 / sigma);  // 0.682689
  const double side = phi(1.5 / sigma) - phi(0.5 / sigma);     // 0.157305
  EXPECT_NEAR(grey[4], 1000.0 * centre * centre, 1e-10);
  EXPECT_NEAR(grey[1], 1000.0 * centre * side, 1e-10);
  EXPECT_NEAR(grey[0], 1000.0 * side * side, 1e-10);
  EXPECT_NEAR(grey[4], 466.0649, 1e-3);
  // Symmetric.
  EXPECT_DOUBLE_EQ(grey[3], grey[5]);
  EXPECT_DOUBLE_EQ(grey[1], grey[7]);
}

TEST(RenderSpot, RightSideLosesTheLeftStrip) {
  // Pixel (0,0) of a spot at the origin with the sensitive strip [0.5 - FF, 0.5] = [-0.3, 0.5].
  const double sigma = 0.5, ff = 0.8;
  const auto grey =
      render(Spot{0.0, 0.0, sigma, 1.0}, response(SensitiveArea::Right, ff), PixelWindow{0, 0, 1, 1});
  EXPECT_NEAR(grey[0], (phi(0.5 / sigma) - phi(-0.3 / sigma)) * (phi(1.0) - phi(-1.0)), 1e-14);
}

TEST(RenderSpot, EnergyIsConservedTimesFillFactor) {
  for (auto area : {SensitiveArea::Right, SensitiveArea::Left, SensitiveArea::Top, SensitiveArea::Bottom,
                    SensitiveArea::CentredSquare, SensitiveArea::LShape}) {
    const auto grey =
        render(Spot{0.3, -0.2, 1.3, 500.0}, response(area, 0.7), PixelWindow::centred(0, 0, 31));
    // Integrating over a whole pixel lattice collects FF of the light up to the lattice's aliasing,
    // which is below 1e-14 for sigma = 1.3.
    EXPECT_NEAR(std::accumulate(grey.begin(), grey.end(), 0.0), 350.0, 1e-9) << toString(area);
  }
}

TEST(RenderSpot, FastPathEqualsDirectPath) {
  // Every shape, windows wider than one 64-column chunk, odd origins, spots far from the window.
  for (auto area : {SensitiveArea::Full, SensitiveArea::Right, SensitiveArea::Left, SensitiveArea::Top,
                    SensitiveArea::Bottom, SensitiveArea::CentredSquare, SensitiveArea::LShape}) {
    const PixelResponse pr = response(area, area == SensitiveArea::Full ? 1.0 : 0.55);
    for (const PixelWindow w :
         {PixelWindow{-3, 5, 7, 4}, PixelWindow{-70, -2, 140, 5}, PixelWindow{500, 500, 5, 5}}) {
      const Spot s{503.37, 502.81, 0.47, 1234.0};
      std::vector<double> fast(static_cast<std::size_t>(w.pixelCount()));
      std::vector<double> direct(fast.size());
      ASSERT_TRUE(renderSpot(s, pr, w, fast));
      ASSERT_TRUE(renderSpotDirect(s, pr, w, direct));
      for (std::size_t i = 0; i < fast.size(); ++i)
        ASSERT_NEAR(fast[i], direct[i], 1e-12 * 1234.0) << toString(area) << " pixel " << i;
    }
  }
}

TEST(RenderSpot, FarTailsKeepRelativeAccuracy) {
  // 8 sigma out both edges are on one side: erfc keeps the digits 1 - erf would lose.
  const auto grey = render(Spot{0.0, 0.0, 0.5, 1.0}, PixelResponse::full(), PixelWindow{4, 0, 1, 1});
  const double expectedX =
      0.5 * (std::erfc(3.5 / 0.5 / std::sqrt(2.0)) - std::erfc(4.5 / 0.5 / std::sqrt(2.0)));
  const double expectedY = phi(1.0) - phi(-1.0);
  EXPECT_NEAR(grey[0] / (expectedX * expectedY), 1.0, 1e-12);
  EXPECT_GT(grey[0], 0.0);
}

TEST(RenderSpot, RefusesBadInputWithoutTouchingTheBuffer) {
  std::vector<double> grey(9, -7.0);
  const PixelWindow w = PixelWindow::centred(0, 0, 3);
  EXPECT_FALSE(renderSpot(Spot{0, 0, 0.0, 1}, PixelResponse::full(), w, grey));
  EXPECT_FALSE(renderSpot(Spot{0, 0, -1.0, 1}, PixelResponse::full(), w, grey));
  EXPECT_FALSE(renderSpot(Spot{std::nan(""), 0, 0.5, 1}, PixelResponse::full(), w, grey));
  EXPECT_FALSE(renderSpot(Spot{0, 0, 0.5, -1}, PixelResponse::full(), w, grey));
  EXPECT_FALSE(renderSpot(Spot{0, 0, 0.5, HUGE_VAL}, PixelResponse::full(), w, grey));
  EXPECT_FALSE(renderSpot(Spot{0, 0, 0.5, 1}, PixelResponse::full(), PixelWindow{0, 0, 0, 3}, grey));
  auto wrongSize = renderSpot(Spot{0, 0, 0.5, 1}, PixelResponse::full(), PixelWindow::centred(0, 0, 5), grey);
  ASSERT_FALSE(wrongSize);
  EXPECT_NE(wrongSize.error().message.find("buffer"), std::string::npos);
  for (double g : grey) EXPECT_EQ(g, -7.0);
}

TEST(Detector, EffectsOffLeaveTheImageAlone) {
  std::vector<double> grey{0.0, 1.5, 300.25};
  Random r(1);
  ASSERT_TRUE(applyDetector(DetectorEffects{}, r, grey));
  EXPECT_EQ(grey, (std::vector<double>{0.0, 1.5, 300.25}));
}

TEST(Detector, OrderIsBackgroundThenSaturationThenQuantisation) {
  DetectorEffects fx;
  fx.backgroundGrey = 0.6;
  fx.fullWellGrey = 255.0;
  fx.quantise = true;
  std::vector<double> grey{0.0, 1.5, 254.8, 900.0, -3.0};
  Random r(1);
  ASSERT_TRUE(applyDetector(fx, r, grey));
  // 0.6 -> 1; 2.1 -> 2; 255.4 -> clipped 255; 900.6 -> 255; -2.4 -> -2 -> clamped 0.
  EXPECT_EQ(grey, (std::vector<double>{1.0, 2.0, 255.0, 255.0, 0.0}));
}

TEST(Detector, ShotNoiseHasPoissonStatisticsInElectrons) {
  // 100 grey at 4 e-/grey: 400 electrons, grey std = sqrt(400) / 4 = 5.
  DetectorEffects fx;
  fx.electronsPerGrey = 4.0;
  std::vector<double> grey(20000, 100.0);
  Random r(5);
  ASSERT_TRUE(applyDetector(fx, r, grey));
  const double n = static_cast<double>(grey.size());
  double mean = 0.0, var = 0.0;
  for (double g : grey) mean += g / n;
  for (double g : grey) var += (g - mean) * (g - mean) / (n - 1.0);
  EXPECT_NEAR(mean, 100.0, 4 * 5.0 / std::sqrt(20000.0));
  EXPECT_NEAR(std::sqrt(var), 5.0, 0.1);
  // Values are multiples of 1/4 grey: whole electrons.
  for (int i = 0; i < 100; ++i) EXPECT_EQ(std::fmod(grey[i] * 4.0, 1.0), 0.0);
}

TEST(Detector, GaussianNoiseStd) {
  DetectorEffects fx;
  fx.noiseStdGrey = 0.2;
  fx.backgroundGrey = 0.5;
  std::vector<double> grey(20000, 0.0);
  Random r(6);
  ASSERT_TRUE(applyDetector(fx, r, grey));
  const double n = static_cast<double>(grey.size());
  double mean = 0.0, var = 0.0;
  for (double g : grey) mean += g / n;
  for (double g : grey) var += (g - mean) * (g - mean) / (n - 1.0);
  EXPECT_NEAR(mean, 0.5, 4 * 0.2 / std::sqrt(20000.0));
  EXPECT_NEAR(std::sqrt(var), 0.2, 0.005);
}

TEST(Detector, RefusesBadEffectsAndSanitisesNaN) {
  Random r(1);
  std::vector<double> grey{1.0};
  DetectorEffects fx;
  fx.noiseStdGrey = -1.0;
  EXPECT_FALSE(applyDetector(fx, r, grey));
  fx = DetectorEffects{};
  fx.fullWellGrey = std::nan("");
  EXPECT_FALSE(applyDetector(fx, r, grey));
  std::vector<double> nan{std::nan("")};
  ASSERT_TRUE(applyDetector(DetectorEffects{}, r, nan));
  EXPECT_EQ(nan[0], 0.0);
}

TEST(Detector, DetectPixelWithPreparedConstantsDrawsApplyDetectorsFramesToTheBit) {
  // A still image's pixels span every branch: no light, a far tail, the sequential search (< 10
  // electrons), PTRS (>= 10) up to the clamp, NaN and a negative value. Five frames drawn pixel by
  // pixel with detectPixel() and the Poisson constants prepared once (as the simulated sensor
  // keeps them with its image) are the frames of applyDetector() on the same image, and the
  // stream after them is the same.
  DetectorEffects fx;
  fx.electronsPerGrey = 3.7;
  fx.backgroundGrey = 2.4;
  fx.noiseStdGrey = 0.3;
  fx.fullWellGrey = 4000.0;
  fx.quantise = true;
  const std::vector<double> clean{0.0, 1e-20, 0.3, 2.5, 2.7, 40.0, 900.0, 1e16, std::nan(""), -1.0};
  std::vector<PoissonMean> shot;
  for (const double c : clean) shot.emplace_back(c * fx.electronsPerGrey);
  Random direct(42), prepared(42);
  std::vector<double> out(clean.size());
  for (int frame = 0; frame < 5; ++frame) {
    std::vector<double> expected = clean;
    ASSERT_TRUE(applyDetector(fx, direct, expected));
    for (std::size_t k = 0; k < clean.size(); ++k) out[k] = detectPixel(fx, shot[k], clean[k], prepared);
    EXPECT_EQ(out, expected) << "frame " << frame;
  }
  EXPECT_EQ(prepared.nextU64(), direct.nextU64());
}

TEST(Detector, QuantisationIsStdRoundToTheBit) {
  // Halves, near-halves, negatives, zeros and values beyond 2^52 round as std::round does.
  std::vector<double> values{0.0,     -0.0,    0.49999999999999994, 0.5,   -0.5, 1.5, 2.5, -2.5,
                             65534.5, 70000.4, 4503599627370497.0,  -1e300};
  for (int k = -400; k <= 400; ++k) values.push_back(k / 8.0 + 1e-13 * k);
  DetectorEffects fx;
  fx.quantise = true;
  std::vector<double> grey = values;
  Random r(1);
  ASSERT_TRUE(applyDetector(fx, r, grey));
  std::vector<std::uint16_t> levels(values.size());
  ASSERT_TRUE(toGreyLevels(values, levels));
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double expected = std::max(0.0, std::round(values[i]));
    EXPECT_EQ(grey[i], expected) << values[i];
    EXPECT_EQ(std::signbit(grey[i]), std::signbit(expected)) << values[i];
    EXPECT_EQ(levels[i], static_cast<std::uint16_t>(std::clamp(std::round(values[i]), 0.0, 65535.0)))
        << values[i];
  }
}

TEST(Detector, ProbabilityAtOrAboveTheThresholdHasTheClosedFormsAnswers) {
  // Normal noise only: grey 0.4 + background 0.1 against 1.5 (threshold 2, rounded), sigma 0.5:
  // the upper tail at z = 2.
  DetectorEffects normalOnly;
  normalOnly.backgroundGrey = 0.1;
  normalOnly.noiseStdGrey = 0.5;
  normalOnly.quantise = true;
  EXPECT_NEAR(probabilityAtOrAbove(normalOnly, 0.4, 2.0), 0.022750131948179209, 1e-15);
  EXPECT_NEAR(probabilityAtOrAbove(normalOnly, 0.4, 1.2), 0.022750131948179209, 1e-15);  // also needs 2
  EXPECT_EQ(probabilityAtOrAbove(normalOnly, 0.4, 0.0), 1.0);  // every level is >= 0
  // Poisson only, 1 electron a grey level, no rounding: P(Poisson(2) >= 3) = 1 - 5 exp(-2).
  DetectorEffects poissonOnly;
  poissonOnly.electronsPerGrey = 1.0;
  EXPECT_NEAR(probabilityAtOrAbove(poissonOnly, 2.0, 3.0), 1.0 - 5.0 * std::exp(-2.0), 1e-14);
  EXPECT_EQ(probabilityAtOrAbove(poissonOnly, 0.0, 3.0), 0.0);
}

TEST(Detector, ProbabilityAtOrAboveIsTheDetectorsFrequency) {
  // Poisson and Normal together (the sensor's case): 400,000 draws of the pixel against the sum.
  DetectorEffects fx;
  fx.electronsPerGrey = 4.0;
  fx.backgroundGrey = 0.3;
  fx.noiseStdGrey = 0.6;
  fx.quantise = true;
  const double clean = 1.1;
  const PoissonMean shot(clean * fx.electronsPerGrey);
  Random random(77);
  constexpr int kDraws = 400000;
  int reached = 0;
  for (int i = 0; i < kDraws; ++i) reached += detectPixel(fx, shot, clean, random) >= 3.0 ? 1 : 0;
  const double expected = probabilityAtOrAbove(fx, clean, 3.0);
  const double se = std::sqrt(expected * (1.0 - expected) / kDraws);
  EXPECT_GT(expected, 0.05);
  EXPECT_NEAR(static_cast<double>(reached) / kDraws, expected, 4.0 * se);
}

TEST(Detector, ThresholdReachFloorIsWhereTheProbabilityCrossesTheGivenOne) {
  DetectorEffects fx;
  fx.backgroundGrey = 0.1;
  fx.noiseStdGrey = 0.5;
  fx.quantise = true;
  // Normal only: the floor is 1.5 - 0.1 - 2 sigma where the upper tail at 2 sigma is asked for.
  EXPECT_NEAR(thresholdReachFloor(fx, 2.0, 0.022750131948179209).value(), 0.4, 1e-9);
  // With shot noise, below the floor is under the probability and just above it is not.
  fx.electronsPerGrey = 79.07;
  fx.noiseStdGrey = 0.2;
  fx.backgroundGrey = 0.02;
  const double floor = thresholdReachFloor(fx, 2.0, 1e-12).value();
  EXPECT_GT(floor, 0.0);
  EXPECT_LT(probabilityAtOrAbove(fx, floor, 2.0), 1e-12);
  EXPECT_GE(probabilityAtOrAbove(fx, floor + 1e-9, 2.0), 1e-12);
  // Noise so high that a dark pixel reaches the threshold often: every pixel counts.
  fx.noiseStdGrey = 2.0;
  EXPECT_EQ(thresholdReachFloor(fx, 2.0, 1e-12).value(), -std::numeric_limits<double>::infinity());
  const auto bad = thresholdReachFloor(fx, 2.0, 0.7);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("probability must be in (0, 0.5)"), std::string::npos);
}

TEST(Detector, ToGreyLevelsRoundsAndClamps) {
  std::vector<double> grey{-4.0, 0.49, 0.5, 2.5, 70000.0, std::nan("")};
  std::vector<std::uint16_t> out(grey.size());
  ASSERT_TRUE(toGreyLevels(grey, out));
  EXPECT_EQ(out, (std::vector<std::uint16_t>{0, 0, 1, 3, 65535, 0}));
  std::vector<std::uint16_t> shortOut(2);
  EXPECT_FALSE(toGreyLevels(grey, shortOut));
}

}  // namespace
}  // namespace sb::analysis

namespace sb::analysis {
namespace {

double sumOf(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0);
}

TEST(PixelModelLShape, AspectOneIsTheSymmetricLShapeAndTheAreaIsTheFillFactor) {
  const auto symmetric = PixelResponse::make(SensitiveArea::LShape, 0.8).value();
  const auto one = PixelResponse::lShape(0.8, 1.0).value();
  const auto wide = PixelResponse::lShape(0.8, 0.7).value();
  const auto window = PixelWindow::centred(0, 0, 9);
  std::vector<double> a(81), b(81), c(81);
  const Spot spot{0.13, -0.21, 0.33, 100.0};
  ASSERT_TRUE(renderSpot(spot, symmetric, window, a));
  ASSERT_TRUE(renderSpot(spot, one, window, b));
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-12);
  // A spot much wider than a pixel sees the fill factor of any layout.
  ASSERT_TRUE(renderSpot({0.0, 0.0, 1.0, 100.0}, wide, window, c));
  EXPECT_NEAR(sumOf(c), 80.0, 0.01);
  EXPECT_FALSE(PixelResponse::lShape(1.0, 1.0));
  EXPECT_FALSE(PixelResponse::lShape(0.8, 0.0));
  EXPECT_FALSE(PixelResponse::lShape(0.2, 10.0));  // a cut wider than the pixel
}

TEST(ErfcTabulated, IsWithinItsBoundOfStdErfcEverywhere) {
  // 200,001 points over [-7, 7] and each node of the core table (to 6.25): |error| < 1.2e-14.
  double largest = 0.0;
  for (int i = -100000; i <= 100000; ++i) {
    const double x = 7e-5 * i;
    largest = std::max(largest, std::abs(erfcTabulated(x) - std::erfc(x)));
  }
  for (int i = 0; i <= 400; ++i)
    largest = std::max(largest, std::abs(erfcTabulated(i / 64.0) - std::erfc(i / 64.0)));
  EXPECT_LT(largest, 1.2e-14);
  EXPECT_EQ(erfcTabulated(30.0), 0.0);
  EXPECT_EQ(erfcTabulated(-30.0), 2.0);
}

TEST(ErfcTabulated, FarTailIsPositiveAndWithinItsRelativeBound) {
  // The far tail (x >= 6.25): relative error < 6e-12 from the erfc table (to 10.25), < 1e-13 from
  // the log table (to 14.25), at 160,001 points over [6.25, 30] and at each node; strictly
  // positive wherever std::erfc is, never above 1e-18.
  double nearLargest = 0.0, farLargest = 0.0;
  const auto check = [&](double x) {
    const double exact = std::erfc(x);
    const double tabulated = erfcTabulated(x);
    ASSERT_EQ(tabulated > 0.0, exact > 0.0) << "x = " << x;
    if (!(exact > 0.0)) return;
    double& largest = x < 10.25 ? nearLargest : farLargest;
    largest = std::max(largest, std::abs(tabulated / exact - 1.0));
  };
  for (int i = 0; i <= 160000; ++i) check(6.25 + 23.75 * i / 160000.0);
  for (int i = 0; i <= 1024; ++i) check(6.25 + i / 256.0);
  for (int i = 0; i <= 128; ++i) check(10.25 + i / 32.0);
  EXPECT_LT(nearLargest, 6e-12);
  EXPECT_LT(farLargest, 1e-13);
  EXPECT_LT(erfcTabulated(6.25), 1e-18);
  EXPECT_GT(erfcTabulated(14.0), 0.0);
  EXPECT_GT(erfcTabulated(-14.0), 1.0);
}

TEST(PixelModelPerturbed, ZeroPerturbationIsRenderSpot) {
  const auto response = PixelResponse::lShape(0.8, 0.7).value();
  const auto window = PixelWindow{-5, -4, 11, 9};
  std::vector<double> a(99), b(99);
  std::vector<PixelPerturbation> none(99);
  const Spot spot{0.31, 0.47, 0.32, 300.0};
  ASSERT_TRUE(renderSpot(spot, response, window, a));
  ASSERT_TRUE(renderSpotPerturbed(spot, response, window, none, b));
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-12);
}

TEST(PixelModelPerturbed, EachPixelIsTheExactIntegralOverItsOwnShiftedScaledArea) {
  const auto response = PixelResponse::lShape(0.8, 0.7).value();
  const auto window = PixelWindow::centred(0, 0, 7);
  std::vector<PixelPerturbation> map(49);
  for (std::size_t i = 0; i < map.size(); ++i) {
    const double k = static_cast<double>(i);
    map[i] = {0.07 * std::sin(1.3 * k), 0.05 * std::cos(0.7 * k), 0.02 * std::sin(2.1 * k)};
  }
  const Spot spot{0.21, -0.38, 0.32, 300.0};
  std::vector<double> grey(49);
  ASSERT_TRUE(renderSpotPerturbed(spot, response, window, map, grey));
  for (int r = 0; r < 7; ++r) {
    for (int c = 0; c < 7; ++c) {
      const auto k = static_cast<std::size_t>(r * 7 + c);
      const auto own = response.perturbed(map[k].dxPx, map[k].dyPx, map[k].scale);
      std::vector<double> one(1);
      ASSERT_TRUE(renderSpotDirect(spot, own, PixelWindow{c - 3, r - 3, 1, 1}, one));
      EXPECT_NEAR(grey[k], one[0], 1e-9 * 300.0) << c << "," << r;
    }
  }
  std::vector<PixelPerturbation> wrongSize(48);
  EXPECT_FALSE(renderSpotPerturbed(spot, response, window, wrongSize, grey));
}

TEST(RenderSpotAstigmatic, AnEllipticalSpotIsTheProductOfItsTwoAxisIntegrals) {
  // Full pixels: pixel (c, r) holds E (Phi((c + 0.5 - x0) / sx) - Phi((c - 0.5 - x0) / sx)) times
  // the same along y with sy; the fast, the direct and the perturbed paths all give it.
  const Spot spot{0.21, -0.38, 0.30, 500.0, 0.42};
  const auto window = PixelWindow::centred(0, 0, 9);
  std::vector<double> fast(81), direct(81), perturbed(81);
  const std::vector<PixelPerturbation> none(81);
  ASSERT_TRUE(renderSpot(spot, PixelResponse::full(), window, fast));
  ASSERT_TRUE(renderSpotDirect(spot, PixelResponse::full(), window, direct));
  ASSERT_TRUE(renderSpotPerturbed(spot, PixelResponse::full(), window, none, perturbed));
  double sumX2 = 0.0, sumY2 = 0.0, total = 0.0;
  for (int r = -4; r <= 4; ++r) {
    for (int c = -4; c <= 4; ++c) {
      const auto k = static_cast<std::size_t>((r + 4) * 9 + (c + 4));
      const double fx = phi((c + 0.5 - 0.21) / 0.30) - phi((c - 0.5 - 0.21) / 0.30);
      const double fy = phi((r + 0.5 + 0.38) / 0.42) - phi((r - 0.5 + 0.38) / 0.42);
      EXPECT_NEAR(fast[k], 500.0 * fx * fy, 1e-10);
      EXPECT_NEAR(direct[k], fast[k], 1e-10);
      EXPECT_NEAR(perturbed[k], fast[k], 1e-10);
      total += fast[k];
      sumX2 += fast[k] * (c - 0.21) * (c - 0.21);
      sumY2 += fast[k] * (r + 0.38) * (r + 0.38);
    }
  }
  EXPECT_NEAR(total, 500.0, 1e-9);
  // The y spread is the wider one (second moments of the sampled spot).
  EXPECT_GT(sumY2, sumX2);
  std::vector<double> grey(81, -7.0);
  EXPECT_FALSE(renderSpot(Spot{0, 0, 0.5, 1, -0.1}, PixelResponse::full(), window, grey));
  EXPECT_FALSE(renderSpot(Spot{0, 0, 0.5, 1, std::nan("")}, PixelResponse::full(), window, grey));
  EXPECT_EQ(grey[0], -7.0);
}

TEST(PixelModelLShape, MirroredYMovesTheCutCornerToTheLowYSide) {
  const auto l = PixelResponse::lShape(0.8, 1.0).value();
  const auto m = l.mirroredY();
  ASSERT_EQ(m.rectCount(), 2);
  double area = 0.0, cy = 0.0, cyl = 0.0;
  for (int j = 0; j < 2; ++j) {
    const auto& r = m.rects()[j];
    const auto& o = l.rects()[j];
    EXPECT_DOUBLE_EQ(r.x0, o.x0);
    EXPECT_DOUBLE_EQ(r.x1, o.x1);
    EXPECT_DOUBLE_EQ(r.y0, -o.y1);
    EXPECT_DOUBLE_EQ(r.y1, -o.y0);
    const double a = (r.x1 - r.x0) * (r.y1 - r.y0);
    area += a;
    cy += a * 0.5 * (r.y0 + r.y1);
    cyl += a * 0.5 * (o.y0 + o.y1);
  }
  EXPECT_NEAR(area, 0.8, 1e-12);
  EXPECT_NEAR(cy, -cyl, 1e-12);  // the area's centre of light moves to the other side of y = 0
  EXPECT_GT(cy, 0.0);
}

}  // namespace
}  // namespace sb::analysis
