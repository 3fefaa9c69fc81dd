#include "analysis/fit_validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/random.h"

namespace sb::analysis {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// The paper's scan: 150 positions 0.02 px apart (3 px).
void scan(double noisePx, std::uint64_t seed, std::vector<double>& x, std::vector<double>& d) {
  Random rng(seed);
  x.clear();
  d.clear();
  for (int i = 0; i < 150; ++i) {
    const double xi = 511.3 + 0.02 * i;
    x.push_back(xi);
    d.push_back(0.062 * std::sin(kTwoPi * xi - 2.56) + 0.01 * std::sin(2.0 * kTwoPi * xi + 0.4) +
                rng.normal(0.0, noisePx));
  }
}

TEST(OutOfSample, NoiseFreeModelPredictsHeldOutPositionsExactly) {
  std::vector<double> x, d;
  scan(0.0, 1, x, d);
  const auto c = outOfSampleResidual(x, d, 2, 2);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_LT(c->inSampleRmsPx, 1e-14);
  EXPECT_LT(c->outOfSampleRmsPx, 1e-14);
  EXPECT_EQ(c->points, 150u);
}

TEST(OutOfSample, HeldOutResidualFollowsTheTheoryAndShowsOverFitting) {
  const double s = 0.01;
  double in2 = 0.0, out2 = 0.0, in20 = 0.0, out20 = 0.0;
  const int seeds = 20;
  for (int seed = 0; seed < seeds; ++seed) {
    std::vector<double> x, d;
    scan(s, 100 + static_cast<std::uint64_t>(seed), x, d);
    const auto k2 = outOfSampleResidual(x, d, 2, 5);
    const auto k20 = outOfSampleResidual(x, d, 20, 5);
    ASSERT_TRUE(k2) << k2.error().message;
    ASSERT_TRUE(k20) << k20.error().message;
    in2 += k2->inSampleRmsPx * k2->inSampleRmsPx / seeds;
    out2 += k2->outOfSampleRmsPx * k2->outOfSampleRmsPx / seeds;
    in20 += k20->inSampleRmsPx * k20->inSampleRmsPx / seeds;
    out20 += k20->outOfSampleRmsPx * k20->outOfSampleRmsPx / seeds;
  }
  // K = 2: p = 5 on 150 (in sample) and 120 (each fold) points.
  EXPECT_NEAR(std::sqrt(in2) / s, std::sqrt(1.0 - 5.0 / 150.0), 0.05);
  EXPECT_NEAR(std::sqrt(out2) / s, std::sqrt(1.0 + 5.0 / 120.0), 0.05);
  // K = 20 (41 coefficients; 50 positions per pixel alias harmonics above 25): the rich model hides
  // noise in sample, sqrt(1 - 41/150) = 0.85, and pays for it outside, sqrt(1 + 41/120) = 1.16.
  EXPECT_NEAR(std::sqrt(in20) / s, std::sqrt(1.0 - 41.0 / 150.0), 0.05);
  EXPECT_NEAR(std::sqrt(out20) / s, std::sqrt(1.0 + 41.0 / 120.0), 0.06);
  EXPECT_GT(std::sqrt(out20) / std::sqrt(in20), 1.25);
}

TEST(OutOfSample, AlternatePositionsKeepEveryPhaseInTraining) {
  std::vector<double> x, d;
  scan(0.01, 4, x, d);
  // 50 positions per pixel, 2 folds: plain alternate positions would train on 25 phases; K = 24
  // (49 coefficients) needs more, and is the richest fit 50 distinct phases allow.
  const auto c = outOfSampleResidual(x, d, 24, 2);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_GT(c->outOfSampleRmsPx, c->inSampleRmsPx);
}

TEST(OutOfSample, RefusesBadFoldsAndTooRichModels) {
  std::vector<double> x, d;
  scan(0.01, 3, x, d);
  EXPECT_FALSE(outOfSampleResidual(x, d, 2, 1));
  EXPECT_FALSE(outOfSampleResidual(x, d, 2, 151));
  EXPECT_FALSE(outOfSampleResidual(x, d, 0, 2));
  const std::vector<double> fewX(x.begin(), x.begin() + 8), fewD(d.begin(), d.begin() + 8);
  const auto r = outOfSampleResidual(fewX, fewD, 3, 2);  // 7 coefficients on 4 points per fold
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("fold"), std::string::npos) << r.error().message;
}

TEST(OutOfSample, WorksOnAnExtraction) {
  const auto geometry = BenchGeometry::create(BenchGeometryParams::paperDefaults());
  ASSERT_TRUE(geometry);
  std::vector<ScanPosition> positions;
  for (int i = 0; i < 150; ++i) {
    const double cmd = 0.0004 * i;
    const double truePx = geometry->imagePoint(cmd, 0.0)->xPx;
    positions.push_back(ScanPosition{cmd, 0.0, truePx + 0.062 * std::sin(kTwoPi * truePx - 2.56), 0.01, 20});
  }
  const auto e = extractScurveOptics(positions, ScanAxis::Outer, *geometry);
  ASSERT_TRUE(e);
  const auto c = outOfSampleResidual(*e, 1, 2);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_LT(c->outOfSampleRmsPx, 1e-4);  // the sine is the whole error (the offset estimate aside)
}

}  // namespace
}  // namespace sb::analysis
