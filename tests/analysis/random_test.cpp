#include "analysis/random.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace sb::analysis {
namespace {

TEST(Random, SplitMixMatchesReferenceOutput) {
  // splitmix64's published first output from state 0.
  std::uint64_t state = 0;
  EXPECT_EQ(splitmix64(state), 0xE220A8397B1DCDAFull);
}

// Golden values: a change of engine, seeding, or any distribution's algorithm shows up here.
TEST(Random, GoldenValuesForSeed42) {
  Random a(42);
  EXPECT_EQ(a.nextU64(), 0x15780b2e0c2ec716ull);
  EXPECT_EQ(a.nextU64(), 0x6104d9866d113a7eull);
  EXPECT_EQ(a.nextU64(), 0xae17533239e499a1ull);
  Random b(42);
  EXPECT_EQ(b.uniform(), 0.083862971059882163);
  EXPECT_EQ(b.uniform(), 0.37898025066266861);
  EXPECT_EQ(b.uniform(), 0.68004341102813937);
  Random c(42);
  EXPECT_EQ(c.normal(), -0.2154467926225308);
  EXPECT_EQ(c.normal(), -0.58617208109103092);
  EXPECT_EQ(c.normal(), 0.89608829497540365);
  // The ziggurat's common case (a variate inside its layer's rectangle) takes one 64-bit draw.
  Random once(42);
  once.normal();
  EXPECT_EQ(once.nextU64(), 0x6104d9866d113a7eull);
  Random d(42);
  EXPECT_EQ(d.poisson(3.5), 1u);
  EXPECT_EQ(d.poisson(50.0), 47u);
  EXPECT_EQ(d.poisson(1e6), 1000830u);
  EXPECT_EQ(d.poisson(0.01), 0u);
  Random e(42);
  EXPECT_EQ(e.split(7).nextU64(), 0x00b6782188affd72ull);
}

TEST(Random, SameSeedSameStreamDifferentSeedDifferentStream) {
  Random a(7), b(7), c(8);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const auto va = a.nextU64();
    EXPECT_EQ(va, b.nextU64());
    differs |= va != c.nextU64();
  }
  EXPECT_TRUE(differs);
}

TEST(Random, SplitIsRepeatableDoesNotAdvanceParentAndStreamsDiffer) {
  Random parent(99);
  Random s1 = parent.split(1);
  Random s1again = parent.split(1);
  Random s2 = parent.split(2);
  Random fresh(99);
  EXPECT_EQ(parent.nextU64(), fresh.nextU64());
  int equal12 = 0;
  for (int i = 0; i < 1000; ++i) {
    const auto v = s1.nextU64();
    EXPECT_EQ(v, s1again.nextU64());
    equal12 += v == s2.nextU64();
  }
  EXPECT_EQ(equal12, 0);
  // Substreams are uncorrelated: the correlation of 20000 uniforms is within 4 standard errors.
  Random u = parent.split(10), v = parent.split(11);
  const int n = 20000;
  double sxy = 0.0;
  for (int i = 0; i < n; ++i) sxy += (u.uniform() - 0.5) * (v.uniform() - 0.5);
  const double corr = sxy / n * 12.0;
  EXPECT_LT(std::fabs(corr), 4.0 / std::sqrt(double(n)));
}

struct Moments {
  double mean = 0.0;
  double variance = 0.0;
};

template <class Draw>
Moments moments(int n, Draw draw) {
  double sum = 0.0, sum2 = 0.0;
  std::vector<double> v(static_cast<std::size_t>(n));
  for (auto& x : v) {
    x = draw();
    sum += x;
  }
  const double mean = sum / n;
  for (double x : v) sum2 += (x - mean) * (x - mean);
  return Moments{mean, sum2 / (n - 1)};
}

TEST(Random, UniformMomentsAndRange) {
  Random r(1);
  double lo = 1.0, hi = 0.0;
  const Moments m = moments(100000, [&] {
    const double u = r.uniform();
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    return u;
  });
  EXPECT_GE(lo, 0.0);
  EXPECT_LT(hi, 1.0);
  // Standard error of the mean: sqrt(1/12 / n) = 9.1e-4; allow 4 of them.
  EXPECT_NEAR(m.mean, 0.5, 4 * 9.1e-4);
  EXPECT_NEAR(m.variance, 1.0 / 12.0, 4 * 2.6e-4);  // se of the variance: sqrt(1/180/n) ~ 2.4e-4
  Random s(2);
  for (int i = 0; i < 1000; ++i) {
    const double x = s.uniform(-3.0, 5.0);
    EXPECT_GE(x, -3.0);
    EXPECT_LT(x, 5.0);
  }
}

TEST(Random, NormalMoments) {
  Random r(3);
  const int n = 200000;
  double sum3 = 0.0, sum4 = 0.0;
  const Moments m = moments(n, [&] {
    const double x = r.normal(2.0, 3.0);
    const double z = (x - 2.0) / 3.0;
    sum3 += z * z * z;
    sum4 += z * z * z * z;
    return x;
  });
  EXPECT_NEAR(m.mean, 2.0, 4 * 3.0 / std::sqrt(double(n)));
  EXPECT_NEAR(m.variance, 9.0, 4 * 9.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sum3 / n, 0.0, 4 * std::sqrt(15.0 / n));  // var of z^3 is 15
  EXPECT_NEAR(sum4 / n, 3.0, 4 * std::sqrt(96.0 / n));  // var of z^4 is 105 - 9 = 96
}

class PoissonMoments : public ::testing::TestWithParam<double> {};

TEST_P(PoissonMoments, MeanAndVarianceEqualTheMean) {
  const double mean = GetParam();
  Random r(static_cast<std::uint64_t>(mean * 1000.0) + 5);
  const int n = 40000;
  const Moments m = moments(n, [&] { return static_cast<double>(r.poisson(mean)); });
  EXPECT_NEAR(m.mean, mean, 4.0 * std::sqrt(mean / n));
  // se of the sample variance of a Poisson: sqrt((2 mean^2 + mean) / n).
  EXPECT_NEAR(m.variance, mean, 4.0 * std::sqrt((2.0 * mean * mean + mean) / n));
}

// Both regimes and the switch between them (10), up to shot noise of 1e6 electrons.
INSTANTIATE_TEST_SUITE_P(Means, PoissonMoments,
                         ::testing::Values(0.05, 1.0, 3.7, 9.99, 10.0, 35.0, 1000.0, 1e6));

TEST(Random, PoissonSmallMeanDistributionMatchesProbabilities) {
  // Exactness check of the small-mean sampler: frequencies of k = 0..6 for mean 2.
  Random r(11);
  const int n = 100000;
  std::vector<int> count(20, 0);
  for (int i = 0; i < n; ++i) {
    const auto k = r.poisson(2.0);
    if (k < count.size()) ++count[k];
  }
  double p = std::exp(-2.0);
  for (int k = 0; k <= 6; ++k) {
    const double expected = n * p;
    EXPECT_NEAR(count[k], expected, 5.0 * std::sqrt(expected)) << "k = " << k;
    p *= 2.0 / (k + 1);
  }
}

TEST(Random, PoissonLargeMeanTailsAreRight) {
  // PTRS is exact: at mean 100 the fraction beyond mean + 2 sqrt(mean) (k >= 121) is 0.02267.
  Random r(12);
  const int n = 100000;
  int above = 0;
  for (int i = 0; i < n; ++i) above += r.poisson(100.0) >= 121;
  EXPECT_NEAR(above / double(n), 0.022669, 5.0 * std::sqrt(0.0227 / n));
}

TEST(Random, PoissonOfNothingOrNonsenseIsZero) {
  Random r(13);
  EXPECT_EQ(r.poisson(0.0), 0u);
  EXPECT_EQ(r.poisson(-5.0), 0u);
  EXPECT_EQ(r.poisson(std::nan("")), 0u);
  EXPECT_GT(r.poisson(HUGE_VAL), 0u);  // clamped, not a hang
}

}  // namespace
}  // namespace sb::analysis
