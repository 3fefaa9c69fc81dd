#include "analysis/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analysis/random.h"

namespace sb::analysis {
namespace {

TEST(Statistics, KnownAnswers) {
  const std::vector<double> v{1.0, 2.0, 3.0, 4.0};
  EXPECT_DOUBLE_EQ(*mean(v), 2.5);
  EXPECT_DOUBLE_EQ(*sampleStd(v), std::sqrt(5.0 / 3.0));
  EXPECT_DOUBLE_EQ(*rms(v), std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(*minimum(v), 1.0);
  EXPECT_DOUBLE_EQ(*maximum(v), 4.0);
  EXPECT_DOUBLE_EQ(*peakToPeak(v), 3.0);
  const Summary s = *summarize(v);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.stdDev, std::sqrt(5.0 / 3.0));
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.peakToPeak, 3.0);
}

TEST(Statistics, StdKeepsPrecisionFarFromZero) {
  // Centroids near 512 px with a spread of 1e-4 px: a one-pass sum of squares would lose it.
  const std::vector<double> v{512.0001, 511.9999, 512.0001, 511.9999};
  EXPECT_NEAR(*sampleStd(v), 1e-4 * std::sqrt(4.0 / 3.0), 1e-12);
}

TEST(Statistics, RefusesEmptyNanAndSingleSampleStd) {
  const std::vector<double> empty;
  EXPECT_FALSE(mean(empty));
  EXPECT_FALSE(rms(empty));
  EXPECT_FALSE(peakToPeak(empty));
  const std::vector<double> withNan{1.0, std::nan(""), 2.0};
  const auto r = mean(withNan);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("index 1"), std::string::npos);
  const std::vector<double> one{3.0};
  EXPECT_DOUBLE_EQ(*mean(one), 3.0);
  EXPECT_FALSE(sampleStd(one));
  EXPECT_FALSE(summarize(one));
  EXPECT_FALSE(positionRandomErrorPx(one));
}

TEST(Statistics, RandomErrorFromKnownStds) {
  const std::vector<std::vector<double>> positions{{10.0, 10.002}, {20.0, 20.004, 20.002}};
  const RandomError e = *randomError(positions);
  ASSERT_EQ(e.positions, 2u);
  EXPECT_NEAR(e.perPositionStdPx[0], 0.002 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(e.perPositionStdPx[1], 0.002, 1e-12);
  EXPECT_NEAR(e.meanStdPx, 0.5 * (0.002 / std::sqrt(2.0) + 0.002), 1e-12);
}

TEST(Statistics, RandomErrorRecoversThePapersMetric) {
  // 100 positions x 20 readings with 0.0036-px noise. E[s] = c4 sigma with c4(20) = 0.98693, and the
  // mean of 100 stds scatters by sigma sqrt(1 - c4^2) / 10.
  Random rng(20130849);
  std::vector<std::vector<double>> positions(100);
  for (auto& p : positions) {
    const double centre = rng.uniform(10.0, 1000.0);
    for (int i = 0; i < 20; ++i) p.push_back(centre + rng.normal(0.0, 0.0036));
  }
  const RandomError e = *randomError(positions);
  const double c4 = 0.98693;
  const double se = 0.0036 * std::sqrt(1.0 - c4 * c4) / 10.0;
  EXPECT_NEAR(e.meanStdPx, c4 * 0.0036, 3.0 * se);
}

TEST(Statistics, RandomErrorRefusesBadPositions) {
  EXPECT_FALSE(randomError(std::vector<std::vector<double>>{}));
  const auto r = randomError(std::vector<std::vector<double>>{{1.0, 2.0}, {3.0}});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("position 1"), std::string::npos);
  EXPECT_FALSE(randomError(std::vector<std::vector<double>>{{1.0, std::nan("")}}));
}

}  // namespace
}  // namespace sb::analysis
