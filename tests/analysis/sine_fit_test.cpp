#include "analysis/sine_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/random.h"

namespace sb::analysis {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * kPi;

double wrapped(double rad) {
  return std::remainder(rad, kTwoPi);
}

struct Curve {
  std::vector<double> x, delta;
};

// The paper's lab scan: 150 points 0.02 px apart (3 px), delta = A sin(2 pi x + phi) + B + noise.
Curve makeSine(double a, double phi, double b, double noisePx, std::uint64_t seed, int n = 150,
               double x0 = 511.3, double dx = 0.02) {
  Random rng(seed);
  Curve c;
  for (int i = 0; i < n; ++i) {
    const double x = x0 + dx * i;
    c.x.push_back(x);
    c.delta.push_back(a * std::sin(kTwoPi * x + phi) + b + (noisePx > 0 ? rng.normal(0.0, noisePx) : 0.0));
  }
  return c;
}

TEST(SineFit, RecoversANoiselessCurveExactly) {
  const Curve c = makeSine(0.062, -2.56, 0.013, 0.0, 1);
  const auto fit = fitSine(c.x, c.delta);
  ASSERT_TRUE(fit) << fit.error().message;
  EXPECT_NEAR(fit->model.amplitudePx, 0.062, 1e-12);
  EXPECT_NEAR(fit->model.phaseRad, -2.56, 1e-10);
  EXPECT_NEAR(fit->model.offsetPx, 0.013, 1e-12);
  EXPECT_NEAR(fit->quality.rSquared, 1.0, 1e-12);
  EXPECT_LT(fit->quality.residualStdPx, 1e-12);
  EXPECT_EQ(fit->quality.pointCount, 150u);
  EXPECT_EQ(fit->quality.degreesOfFreedom, 147);
  EXPECT_TRUE(fit->quality.usable) << fit->quality.reason;
}

TEST(SineFit, RecoversThePapersEquation16FromNoisyData) {
  // delta = 0.062 sin(2 pi x - 2.56), 0.03 px noise: A's standard error is about
  // 0.03 sqrt(2 / 150) = 0.0035 px.
  const Curve c = makeSine(0.062, -2.56, 0.0, 0.03, 16);
  const SineFit fit = *fitSine(c.x, c.delta);
  EXPECT_NEAR(fit.amplitudeSePx, 0.03 * std::sqrt(2.0 / 150.0), 0.0008);
  EXPECT_NEAR(fit.model.amplitudePx, 0.062, 3 * fit.amplitudeSePx);
  EXPECT_NEAR(wrapped(fit.model.phaseRad + 2.56), 0.0, 3 * fit.phaseSeRad);
  EXPECT_NEAR(fit.model.offsetPx, 0.0, 3 * fit.offsetSePx);
  EXPECT_NEAR(fit.quality.residualStdPx, 0.03, 0.005);
  EXPECT_TRUE(fit.quality.usable);
}

TEST(SineFit, SpreadOverSeedsMatchesTheReportedStandardErrors) {
  constexpr int kSeeds = 300;
  double sumA = 0, sumA2 = 0, sumP = 0, sumP2 = 0, sumB = 0, sumB2 = 0;
  double seA = 0, seP = 0, seB = 0;
  int within = 0;
  for (int s = 0; s < kSeeds; ++s) {
    const Curve c = makeSine(0.062, -2.56, 0.01, 0.03, 1000 + s);
    const SineFit fit = *fitSine(c.x, c.delta);
    const double dA = fit.model.amplitudePx - 0.062;
    const double dP = wrapped(fit.model.phaseRad + 2.56);
    const double dB = fit.model.offsetPx - 0.01;
    sumA += dA, sumA2 += dA * dA, sumP += dP, sumP2 += dP * dP, sumB += dB, sumB2 += dB * dB;
    seA += fit.amplitudeSePx, seP += fit.phaseSeRad, seB += fit.offsetSePx;
    within += std::abs(dA) < 3 * fit.amplitudeSePx && std::abs(dP) < 3 * fit.phaseSeRad;
  }
  auto spread = [&](double sum, double sum2) {
    return std::sqrt(sum2 / kSeeds - (sum / kSeeds) * (sum / kSeeds));
  };
  // The std of a 300-sample spread is known to about 4 %; allow 15 %.
  EXPECT_NEAR(spread(sumA, sumA2) / (seA / kSeeds), 1.0, 0.15);
  EXPECT_NEAR(spread(sumP, sumP2) / (seP / kSeeds), 1.0, 0.15);
  EXPECT_NEAR(spread(sumB, sumB2) / (seB / kSeeds), 1.0, 0.15);
  // Unbiased: the mean error is within 3 standard errors of the mean.
  EXPECT_LT(std::abs(sumA / kSeeds), 3 * (seA / kSeeds) / std::sqrt(kSeeds));
  EXPECT_LT(std::abs(sumP / kSeeds), 3 * (seP / kSeeds) / std::sqrt(kSeeds));
  EXPECT_GE(within, kSeeds * 98 / 100);
}

TEST(SineFit, NormalisesToPositiveAmplitudeAndPhaseInMinusPiToPi) {
  // A negative amplitude is the same curve with phase + pi (the paper's eq. 14 vs eq. 16).
  const Curve c = makeSine(-0.05, 0.3, 0.0, 0.0, 1);
  const SineFit fit = *fitSine(c.x, c.delta);
  EXPECT_NEAR(fit.model.amplitudePx, 0.05, 1e-12);
  EXPECT_NEAR(fit.model.phaseRad, 0.3 - kPi, 1e-10);
  for (double phi = -3.1; phi <= 3.1; phi += 0.37) {
    const SineFit f = *fitSine(c.x, makeSine(0.04, phi, 0.0, 0.0, 1).delta);
    EXPECT_GT(f.model.phaseRad, -kPi);
    EXPECT_LE(f.model.phaseRad, kPi);
    EXPECT_NEAR(f.model.phaseRad, phi, 1e-10);
  }
}

TEST(SineFit, WeightedFitUsesRelativeWeights) {
  Random rng(77);
  std::vector<double> x, delta, w, w100;
  for (int i = 0; i < 150; ++i) {
    const double sigma = 0.01 + 0.04 * (i % 5) / 4.0;
    x.push_back(0.02 * i);
    delta.push_back(0.062 * std::sin(kTwoPi * x.back() - 2.56) + rng.normal(0.0, sigma));
    w.push_back(1.0 / (sigma * sigma));
    w100.push_back(100.0 * w.back());
  }
  const SineFit weighted = *fitSine(x, delta, w);
  const SineFit unweighted = *fitSine(x, delta);
  EXPECT_TRUE(weighted.quality.weighted);
  EXPECT_NEAR(weighted.model.amplitudePx, 0.062, 3 * weighted.amplitudeSePx);
  EXPECT_NEAR(wrapped(weighted.model.phaseRad + 2.56), 0.0, 3 * weighted.phaseSeRad);
  // Down-weighting the noisy points makes the estimate better than the unweighted one.
  EXPECT_LT(weighted.amplitudeSePx, unweighted.amplitudeSePx);
  // chi2 / dof is about 1 when the weights are 1 / sigma^2.
  EXPECT_NEAR(weighted.quality.reducedChi2, 1.0, 0.25);
  // Scaling all weights changes neither the estimate nor its standard error.
  const SineFit scaled = *fitSine(x, delta, w100);
  EXPECT_NEAR(scaled.model.amplitudePx, weighted.model.amplitudePx, 1e-12);
  EXPECT_NEAR(scaled.amplitudeSePx, weighted.amplitudeSePx, 1e-12);
}

TEST(HarmonicFit, RecoversThreeHarmonicsExactly) {
  std::vector<double> x, delta;
  for (int i = 0; i < 150; ++i) {
    const double t = 100.0 + 0.02 * i;
    x.push_back(t);
    delta.push_back(0.004 + 0.03 * std::cos(kTwoPi * t) - 0.05 * std::sin(kTwoPi * t) +
                    0.01 * std::cos(2 * kTwoPi * t) + 0.007 * std::sin(3 * kTwoPi * t));
  }
  const HarmonicFit fit = *fitHarmonics(x, delta, 3);
  ASSERT_EQ(fit.model.harmonics(), 3);
  EXPECT_NEAR(fit.model.offsetPx, 0.004, 1e-12);
  EXPECT_NEAR(fit.model.cosPx[0], 0.03, 1e-12);
  EXPECT_NEAR(fit.model.sinPx[0], -0.05, 1e-12);
  EXPECT_NEAR(fit.model.cosPx[1], 0.01, 1e-12);
  EXPECT_NEAR(fit.model.sinPx[1], 0.0, 1e-12);
  EXPECT_NEAR(fit.model.cosPx[2], 0.0, 1e-12);
  EXPECT_NEAR(fit.model.sinPx[2], 0.007, 1e-12);
  // Harmonic 1 as A sin(2 pi x + phi): A cos(phi) = b_1, A sin(phi) = a_1.
  EXPECT_NEAR(fit.terms[0].amplitudePx, std::hypot(0.03, 0.05), 1e-12);
  EXPECT_NEAR(fit.terms[0].phaseRad, std::atan2(0.03, -0.05), 1e-10);
  EXPECT_NEAR(fit.terms[1].phaseRad, kPi / 2, 1e-9);
  for (double t : {0.1, 0.37, 0.9})
    EXPECT_NEAR(evaluate(fit.model, t),
                0.004 + 0.03 * std::cos(kTwoPi * t) - 0.05 * std::sin(kTwoPi * t) +
                    0.01 * std::cos(2 * kTwoPi * t) + 0.007 * std::sin(3 * kTwoPi * t),
                1e-12);
}

TEST(HarmonicFit, NoisyHarmonicsWithinThreeStandardErrors) {
  Random rng(3);
  std::vector<double> x, delta;
  for (int i = 0; i < 150; ++i) {
    const double t = 0.02 * i;
    x.push_back(t);
    delta.push_back(0.06 * std::sin(kTwoPi * t + 1.0) + 0.02 * std::sin(2 * kTwoPi * t - 0.5) +
                    0.01 * std::sin(3 * kTwoPi * t + 2.0) + rng.normal(0.0, 0.01));
  }
  const HarmonicFit fit = *fitHarmonics(x, delta, 3);
  const double amp[] = {0.06, 0.02, 0.01}, phase[] = {1.0, -0.5, 2.0};
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(fit.terms[k].amplitudePx, amp[k], 3 * fit.terms[k].amplitudeSePx) << k;
    EXPECT_NEAR(wrapped(fit.terms[k].phaseRad - phase[k]), 0.0, 3 * fit.terms[k].phaseSeRad) << k;
  }
  EXPECT_TRUE(fit.quality.usable);
}

TEST(HarmonicFit, OneHarmonicEqualsTheSineFit) {
  const Curve c = makeSine(0.062, -2.56, 0.002, 0.03, 9);
  const SineFit sine = *fitSine(c.x, c.delta);
  const HarmonicFit harmonic = *fitHarmonics(c.x, c.delta, 1);
  EXPECT_NEAR(harmonic.terms[0].amplitudePx, sine.model.amplitudePx, 1e-12);
  EXPECT_NEAR(harmonic.terms[0].phaseRad, sine.model.phaseRad, 1e-10);
  EXPECT_NEAR(harmonic.terms[0].amplitudeSePx, sine.amplitudeSePx, 1e-12);
  EXPECT_NEAR(harmonic.terms[0].phaseSeRad, sine.phaseSeRad, 1e-10);
  EXPECT_NEAR(harmonic.offsetSePx, sine.offsetSePx, 1e-12);
  const HarmonicModel fromSine = HarmonicModel::fromSine(sine.model);
  for (double t : {0.0, 0.3, 0.77}) {
    EXPECT_NEAR(fromSine.valueAt(t), sine.model.valueAt(t), 1e-15);
    EXPECT_NEAR(fromSine.slopeAt(t), sine.model.slopeAt(t), 1e-14);
  }
}

TEST(SineFit, RefusesBadInput) {
  const std::vector<double> empty;
  EXPECT_FALSE(fitSine(empty, empty));
  const std::vector<double> one{0.5};
  EXPECT_FALSE(fitSine(one, one));
  const std::vector<double> x3{0.1, 0.2, 0.3}, d2{0.0, 0.1};
  EXPECT_FALSE(fitSine(x3, d2));
  EXPECT_FALSE(fitSine(x3, x3));  // three points leave no residual degree of freedom
  Curve c = makeSine(0.062, -2.56, 0.0, 0.0, 1);
  c.delta[17] = std::nan("");
  const auto nan = fitSine(c.x, c.delta);
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.error().message.find("point 17"), std::string::npos);
  c.delta[17] = 0.0;
  std::vector<double> w(c.x.size(), 1.0);
  w[3] = 0.0;
  EXPECT_FALSE(fitSine(c.x, c.delta, w));
  w.pop_back();
  EXPECT_FALSE(fitSine(c.x, c.delta, w));
}

TEST(SineFit, RefusesADesignWithAllPointsAtOnePhase) {
  // x and x + integer are the same phase of the pixel: sin, cos and 1 are then dependent columns.
  std::vector<double> same(20, 0.25), shifted, delta(20, 0.01);
  for (int i = 0; i < 20; ++i) shifted.push_back(0.3 + i);
  const auto r = fitSine(same, delta);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::NotUsable);
  EXPECT_NE(r.error().message.find("rank-deficient"), std::string::npos);
  EXPECT_FALSE(fitSine(shifted, delta));
}

TEST(SineFit, FlagsZeroVarianceAndAnAmplitudeBelowItsError) {
  const Curve c = makeSine(0.0, 0.0, 0.02, 0.0, 1);
  const SineFit constant = *fitSine(c.x, c.delta);
  EXPECT_FALSE(constant.quality.usable);
  EXPECT_NE(constant.quality.reason.find("zero variance"), std::string::npos);
  EXPECT_NEAR(constant.model.offsetPx, 0.02, 1e-12);
  // A pure second harmonic on a uniform grid has no first-harmonic component at all.
  std::vector<double> x, delta;
  for (int i = 0; i < 100; ++i) {
    x.push_back(0.01 * i);
    delta.push_back(0.03 * std::cos(2 * kTwoPi * x.back()));
  }
  const SineFit second = *fitSine(x, delta);
  EXPECT_FALSE(second.quality.usable);
  EXPECT_NE(second.quality.reason.find("standard error"), std::string::npos);
  EXPECT_TRUE(std::isfinite(second.phaseSeRad));
}

TEST(HarmonicFit, RefusesBadHarmonicCounts) {
  const Curve c = makeSine(0.062, -2.56, 0.0, 0.0, 1, 7);
  EXPECT_FALSE(fitHarmonics(c.x, c.delta, 0));
  EXPECT_FALSE(fitHarmonics(c.x, c.delta, kMaxHarmonics + 1));
  EXPECT_FALSE(fitHarmonics(c.x, c.delta, 3));  // 7 points for 7 parameters
  EXPECT_TRUE(fitHarmonics(c.x, c.delta, 2));
}

TEST(SineModel, EvaluatesAndBoundsItsSlope) {
  const SineModel m{0.062, -2.56, 0.01};
  EXPECT_NEAR(evaluate(m, 0.25), 0.062 * std::sin(kPi / 2 - 2.56) + 0.01, 1e-15);
  EXPECT_NEAR(m.maxAbsSlope(), kTwoPi * 0.062, 1e-15);
  EXPECT_NEAR(m.slopeAt(0.0), kTwoPi * 0.062 * std::cos(-2.56), 1e-15);
}

}  // namespace
}  // namespace sb::analysis
