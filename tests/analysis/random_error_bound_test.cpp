#include "analysis/random_error_bound.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sb::analysis {
namespace {

TEST(RandomErrorBound, WellSampledLimitIsTheClosedForm) {
  PhotometricParams p;
  p.signalElectrons = 1e5;
  p.sigmaPx = 2.0;
  p.windowSidePx = 21;
  p.phaseSteps = 4;
  const auto b = randomErrorBound(p);
  ASSERT_TRUE(b) << b.error().message;
  const double closed = std::sqrt(4.0 + 1.0 / 12.0) / std::sqrt(1e5);
  EXPECT_NEAR(b->meanXPx / closed, 1.0, 1e-4);
  EXPECT_NEAR(b->meanYPx / closed, 1.0, 1e-4);
  EXPECT_EQ(b->positions, 16);
  EXPECT_LE(b->minXPx, b->meanXPx);
  EXPECT_GE(b->maxXPx, b->meanXPx);
}

TEST(RandomErrorBound, NoiseRaisesItAndAOneSidedPixelBreaksTheSymmetry) {
  PhotometricParams p = PhotometricParams::fromGrey(400.0, 2.47, 0.2, 0.02, 0.5);
  EXPECT_DOUBLE_EQ(p.signalElectrons, 988.0);
  const auto quiet = randomErrorBound(p);
  p.readNoiseElectrons *= 10.0;
  const auto noisy = randomErrorBound(p);
  ASSERT_TRUE(quiet && noisy);
  EXPECT_GT(noisy->meanXPx, quiet->meanXPx);
  EXPECT_NEAR(quiet->meanXPx, quiet->meanYPx, 1e-12);  // full pixels: x and y alike

  p.area = SensitiveArea::Right;
  p.fillFactor = 0.8;
  const auto right = randomErrorBound(p);
  ASSERT_TRUE(right);
  // The narrowed sensitive width sharpens the response along x: the axes no longer agree.
  EXPECT_GT(std::abs(right->meanXPx / right->meanYPx - 1.0), 0.01);
}

TEST(RandomErrorBound, ComparisonGivesTheRatio) {
  RandomErrorBound b;
  b.meanXPx = 0.002;
  b.meanYPx = 0.004;
  const auto c = compareWithBound(0.0036, 0.0036, b);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->ratioX, 1.8, 1e-12);
  EXPECT_NEAR(c->ratioY, 0.9, 1e-12);
  EXPECT_FALSE(compareWithBound(-1.0, 0.0, b));
  EXPECT_FALSE(compareWithBound(0.1, 0.1, RandomErrorBound{}));
}

TEST(RandomErrorBound, RefusesBadParameters) {
  PhotometricParams p;
  EXPECT_FALSE(randomErrorBound(p));  // no signal
  p.signalElectrons = 1000.0;
  p.windowSidePx = 4;
  EXPECT_FALSE(randomErrorBound(p));
  p.windowSidePx = 5;
  p.area = SensitiveArea::Right;
  p.fillFactor = 0.0;  // outside (0, 1]
  EXPECT_FALSE(randomErrorBound(p));
}

}  // namespace
}  // namespace sb::analysis
