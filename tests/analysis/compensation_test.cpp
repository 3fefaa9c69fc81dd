#include "analysis/compensation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/random.h"
#include "analysis/statistics.h"

namespace sb::analysis {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

TEST(Compensation, FixedPointInvertsTheModelExactly) {
  const SineModel m{0.062, -2.56, 0.01};
  for (double x = 510.0; x < 513.0; x += 0.037) {
    const auto c = compensate(m, x + m.valueAt(x));
    ASSERT_TRUE(c);
    EXPECT_TRUE(c->converged);
    EXPECT_LT(c->iterations, 40);
    EXPECT_NEAR(c->xPx, x, 1e-11);
  }
}

TEST(Compensation, FixedPointBeatsNaiveSubtractionByTheSecondOrderTerm) {
  // Naive: xm - delta(xm) = x + delta(x) - delta(x + delta(x)) = x - delta'(x) delta(x) + R, with
  // |R| <= max|delta''| delta(x)^2 / 2 (Taylor with Lagrange remainder).
  const SineModel m{0.062, -2.56, 0.0};
  const double maxCurvature = kTwoPi * kTwoPi * m.amplitudePx;
  double naiveSq = 0.0, fixedSq = 0.0;
  int n = 0;
  for (double x = 0.0; x < 1.0; x += 0.01, ++n) {
    const double d = m.valueAt(x);
    const double xm = x + d;
    const double naiveError = (xm - m.valueAt(xm)) - x;
    const double secondOrder = -m.slopeAt(x) * d;
    EXPECT_LE(std::abs(naiveError - secondOrder), 0.5 * maxCurvature * d * d + 1e-15) << x;
    const double fixedError = compensate(m, xm)->xPx - x;
    naiveSq += naiveError * naiveError;
    fixedSq += fixedError * fixedError;
  }
  // RMS of delta' delta for a sine: (2 pi A^2) * rms(sin cos) = 2 pi A^2 / (2 sqrt 2) = 0.0085 px.
  EXPECT_NEAR(std::sqrt(naiveSq / n), kTwoPi * m.amplitudePx * m.amplitudePx / (2 * std::sqrt(2.0)), 0.003);
  EXPECT_LT(std::sqrt(fixedSq / n), 1e-12);
}

TEST(Compensation, HarmonicModelRoundTrip) {
  HarmonicModel m;
  m.offsetPx = -0.02;
  m.cosPx = {0.03, 0.01, -0.004};
  m.sinPx = {-0.04, 0.002, 0.006};
  std::vector<double> truth, measured;
  for (double x = 100.0; x < 103.0; x += 0.02) {
    truth.push_back(x);
    measured.push_back(x + m.valueAt(x));
  }
  const auto back = compensateAll(m, measured);
  ASSERT_TRUE(back) << back.error().message;
  for (std::size_t i = 0; i < truth.size(); ++i) EXPECT_NEAR((*back)[i], truth[i], 1e-11);
}

TEST(Compensation, AKnownCurveCompensatedByItsOwnModelLeavesOnlyTheNoise) {
  const auto g = *BenchGeometry::create(BenchGeometryParams::paperDefaults());
  const SineModel truth{0.062, -2.56, 0.0};
  Random rng(438);
  const double noise = 0.027;  // the paper's residual after compensation
  std::vector<ScanPosition> scan;
  for (int i = 0; i < 150; ++i) {
    const double cmd = 0.0004 * i;
    const double x = g.imagePoint(cmd, 0.0)->xPx;
    scan.push_back(ScanPosition{cmd, 0.0, x + truth.valueAt(x) + rng.normal(0.0, noise), 0.1, 20});
  }
  const ScurveExtraction ex = *extractScurveOptics(scan, ScanAxis::Outer, g, 0.0);
  const CompensationReport r = *compensateScurve(ex, HarmonicModel::fromSine(truth));
  // Before: sqrt(A^2 / 2 + noise^2) = 0.052 px; after: the noise.
  EXPECT_NEAR(r.stdBeforePx, std::sqrt(truth.amplitudePx * truth.amplitudePx / 2 + noise * noise), 0.005);
  EXPECT_NEAR(r.stdAfterPx, noise, 0.004);
  EXPECT_NEAR(r.improvementPercent, (r.stdBeforePx - r.stdAfterPx) / r.stdBeforePx * 100.0, 1e-12);
  EXPECT_GT(r.improvementPercent, 35.0);
  ASSERT_EQ(r.residualErrorPx.size(), 150u);
  // Compensating with the model fitted from the same scan does about as well.
  const ScurveFit fit = *fitScurve(ex);
  const CompensationReport own = *compensateScurve(ex, fit.model());
  EXPECT_NEAR(own.stdAfterPx, noise, 0.004);
}

TEST(Compensation, ImprovementArithmeticOfThePaper) {
  // 0.048 -> 0.027 px is 43.75 %, printed as 43.8 % in the paper.
  EXPECT_NEAR(*improvementPercent(0.048, 0.027), 43.75, 1e-9);
  EXPECT_NEAR(*improvementPercent(0.056, 0.036), 35.714, 1e-3);  // Table 2, 8 deg
  EXPECT_NEAR(*improvementPercent(0.03, 0.04), -33.333, 1e-3);   // a model that makes it worse
  EXPECT_FALSE(improvementPercent(0.0, 0.01));
  EXPECT_FALSE(improvementPercent(std::nan(""), 0.01));
  EXPECT_FALSE(improvementPercent(0.04, -0.01));
}

TEST(Compensation, RefusesANonContractingModel) {
  const SineModel steep{0.16, 0.0, 0.0};  // 2 pi A = 1.005
  const auto r = compensate(steep, 1.0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("contraction"), std::string::npos);
  EXPECT_TRUE(compensate(SineModel{0.15, 0.0, 0.0}, 1.0));
  EXPECT_FALSE(compensate(SineModel{0.05, 0.0, 0.0}, std::nan("")));
  HarmonicModel mismatched;
  mismatched.cosPx = {0.01};
  EXPECT_FALSE(compensate(mismatched, 1.0));
  EXPECT_FALSE(compensate(SineModel{0.05, 0.0, 0.0}, 1.0, CompensationOptions{0.0, 10}));
  EXPECT_FALSE(compensate(SineModel{0.05, 0.0, 0.0}, 1.0, CompensationOptions{1e-12, 0}));
}

TEST(Compensation, ReportsNonConvergence) {
  const SineModel m{0.15, 0.3, 0.0};  // contraction factor 0.94: slow
  const auto c = compensate(m, 0.4, CompensationOptions{1e-12, 3});
  ASSERT_TRUE(c);
  EXPECT_FALSE(c->converged);
  EXPECT_EQ(c->iterations, 3);
  const std::vector<double> xs{0.1, 0.4};
  const auto all = compensateAll(HarmonicModel::fromSine(m), xs, CompensationOptions{1e-12, 3});
  ASSERT_FALSE(all);
  EXPECT_NE(all.error().message.find("did not converge"), std::string::npos);
  const auto slow = compensate(m, 0.4, CompensationOptions{1e-12, 2000});
  ASSERT_TRUE(slow);
  EXPECT_TRUE(slow->converged);
  EXPECT_NEAR(slow->xPx + m.valueAt(slow->xPx), 0.4, 1e-11);
}

}  // namespace
}  // namespace sb::analysis
