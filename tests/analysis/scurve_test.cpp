#include "analysis/scurve.h"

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

struct Truth {
  double amplitudePx = 0.062;
  double phaseRad = -2.56;
  double offsetPx = 0.01;     // the S-curve's own B
  double alignmentPx = 0.37;  // the constant the optics cannot know (collimator, principal point)
};

// The paper's lab scan: 150 steps of 0.0004 deg (about 0.02 px, 3 px in all) starting at startDeg,
// the other axis at 0; each position's mean centroid carries noiseMeanPx of noise.
std::vector<ScanPosition> synthesise(const BenchGeometry& g, ScanAxis axis, double startDeg, const Truth& t,
                                     double noiseMeanPx, std::uint64_t seed, int n = 150) {
  Random rng(seed);
  std::vector<ScanPosition> scan;
  for (int i = 0; i < n; ++i) {
    const double cmd = startDeg + 0.0004 * i;
    const ImagePoint p = axis == ScanAxis::Outer ? *g.imagePoint(cmd, 0.0) : *g.imagePoint(0.0, cmd);
    const double truePx = (axis == ScanAxis::Outer ? p.xPx : p.yPx) + t.alignmentPx;
    const double measured = truePx + t.amplitudePx * std::sin(kTwoPi * truePx + t.phaseRad) + t.offsetPx +
                            (noiseMeanPx > 0 ? rng.normal(0.0, noiseMeanPx) : 0.0);
    scan.push_back(ScanPosition{cmd, 0.0, measured, noiseMeanPx * std::sqrt(20.0) + 1e-3, 20});
  }
  return scan;
}

// Least-squares slope of the errors against the true position (px per px).
double errorTrend(const ScurveExtraction& ex) {
  double mx = 0, my = 0;
  for (const auto& p : ex.points) mx += p.truePx, my += p.errorPx;
  mx /= static_cast<double>(ex.points.size());
  my /= static_cast<double>(ex.points.size());
  double sxx = 0, sxy = 0;
  for (const auto& p : ex.points)
    sxx += (p.truePx - mx) * (p.truePx - mx), sxy += (p.truePx - mx) * (p.errorPx - my);
  return sxy / sxx;
}

BenchGeometry paperGeometry() {
  return *BenchGeometry::create(BenchGeometryParams::paperDefaults());
}

TEST(Scurve, KnownOffsetRecoversTheCurveExactly) {
  const BenchGeometry g = paperGeometry();
  const Truth t;
  const auto scan = synthesise(g, ScanAxis::Outer, 0.0, t, 0.0, 1);
  const auto ex = extractScurveOptics(scan, ScanAxis::Outer, g, t.alignmentPx);
  ASSERT_TRUE(ex) << ex.error().message;
  EXPECT_FALSE(ex->offsetEstimated);
  EXPECT_TRUE(ex->usable) << ex->reason;
  EXPECT_NEAR(ex->spanPx, 149 * 0.0004 * g.focalPx() * kPi / 180.0, 1e-3);
  const ScurveFit fit = *fitScurve(*ex);
  EXPECT_NEAR(fit.sine.model.amplitudePx, t.amplitudePx, 1e-10);
  EXPECT_NEAR(fit.sine.model.phaseRad, t.phaseRad, 1e-9);
  EXPECT_NEAR(fit.sine.model.offsetPx, t.offsetPx, 1e-10);
  EXPECT_NE(fit.note.find("known offset"), std::string::npos);
}

TEST(Scurve, OpticsMethodAtTheCentreWithinThreeStandardErrors) {
  const BenchGeometry g = paperGeometry();
  const Truth t;
  for (std::uint64_t seed : {11u, 12u, 13u, 14u}) {
    const auto ex =
        extractScurveOptics(synthesise(g, ScanAxis::Outer, 0.0, t, 0.03, seed), ScanAxis::Outer, g);
    ASSERT_TRUE(ex) << ex.error().message;
    EXPECT_EQ(ex->method, TruthMethod::Optics);
    EXPECT_NEAR(ex->scalePxPerDeg, plateScalePxPerDeg(0.0, g.focalPx()), 1e-3);
    EXPECT_NEAR(ex->offsetPx, t.alignmentPx + t.offsetPx, 0.01);
    EXPECT_NEAR(ex->errorMeanPx, 0.0, 1e-12);
    const ScurveFit fit = *fitScurve(*ex);
    ASSERT_TRUE(fit.usable) << fit.reason;
    EXPECT_NEAR(fit.sine.model.amplitudePx, t.amplitudePx, 3 * fit.sine.amplitudeSePx) << seed;
    // The estimated offset absorbs B: phi is referred to a position shifted by B.
    EXPECT_NEAR(wrapped(fit.sine.model.phaseRad - (t.phaseRad - kTwoPi * t.offsetPx)), 0.0,
                3 * fit.sine.phaseSeRad)
        << seed;
    EXPECT_NE(fit.note.find("absorbs"), std::string::npos);
  }
}

TEST(Scurve, LinearMethodAtTheCentreWithinThreeStandardErrors) {
  const BenchGeometry g = paperGeometry();
  const Truth t;
  for (std::uint64_t seed : {21u, 22u, 23u, 24u}) {
    const auto ex = extractScurveLinear(synthesise(g, ScanAxis::Outer, 0.0, t, 0.03, seed), ScanAxis::Outer);
    ASSERT_TRUE(ex) << ex.error().message;
    EXPECT_EQ(ex->method, TruthMethod::LinearFit);
    EXPECT_NEAR(ex->scalePxPerDeg / plateScalePxPerDeg(0.0, g.focalPx()), 1.0, 0.03);
    const ScurveFit fit = *fitScurve(*ex);
    ASSERT_TRUE(fit.usable) << fit.reason;
    EXPECT_NEAR(fit.sine.model.amplitudePx, t.amplitudePx, 3 * fit.sine.amplitudeSePx) << seed;
    EXPECT_NEAR(wrapped(fit.sine.model.phaseRad - (t.phaseRad - kTwoPi * t.offsetPx)), 0.0,
                3 * fit.sine.phaseSeRad)
        << seed;
    EXPECT_NE(fit.note.find("least-squares line"), std::string::npos);
  }
}

TEST(Scurve, LinearMethodIsBiasedByTheSineItFitsThrough) {
  // Noise-free: the optics method is exact, the line through an S-curve over 3 px takes a slope
  // of order 6 A / (pi N^2) from it, which leaks into the fitted curve by a few percent of A.
  const BenchGeometry g = paperGeometry();
  const Truth t;
  const auto scan = synthesise(g, ScanAxis::Outer, 0.0, t, 0.0, 1);
  const ScurveFit optics = *fitScurve(*extractScurveOptics(scan, ScanAxis::Outer, g, t.alignmentPx));
  const ScurveFit linear = *fitScurve(*extractScurveLinear(scan, ScanAxis::Outer));
  EXPECT_NEAR(optics.sine.model.amplitudePx, t.amplitudePx, 1e-10);
  const double bias = std::abs(linear.sine.model.amplitudePx - t.amplitudePx);
  EXPECT_GT(bias, 1e-4);
  EXPECT_LT(bias, 0.1 * t.amplitudePx);
}

TEST(Scurve, JointLinearFitRemovesThatBias) {
  const BenchGeometry g = paperGeometry();
  const Truth t;
  for (double start : {0.0, 8.0}) {
    const auto scan = synthesise(g, ScanAxis::Outer, start, t, 0.0, 1);
    const auto ex = extractScurveLinearJoint(scan, ScanAxis::Outer);
    ASSERT_TRUE(ex) << ex.error().message;
    EXPECT_EQ(ex->method, TruthMethod::LinearJointFit);
    const ScurveFit fit = *fitScurve(*ex);
    // At 8 deg a line cannot follow f tan(theta) exactly: 3e-5 px of curvature is left over the scan.
    EXPECT_NEAR(fit.sine.model.amplitudePx, t.amplitudePx, 1e-5) << start;
    EXPECT_LT(fit.sine.quality.residualStdPx, 1e-4) << start;
    // The line's own bias is gone, so the only phase shift left is the absorbed B (plus the
    // mean of the sine over 3.04 periods, ~1e-4 px).
    EXPECT_NEAR(wrapped(fit.sine.model.phaseRad - (t.phaseRad - kTwoPi * t.offsetPx)), 0.0, 0.01) << start;
  }
  for (std::uint64_t seed : {31u, 32u, 33u}) {
    const auto ex =
        extractScurveLinearJoint(synthesise(g, ScanAxis::Outer, 0.0, t, 0.03, seed), ScanAxis::Outer, 3);
    ASSERT_TRUE(ex) << ex.error().message;
    const ScurveFit fit = *fitScurve(*ex);
    EXPECT_NEAR(fit.sine.model.amplitudePx, t.amplitudePx, 3 * fit.sine.amplitudeSePx) << seed;
    EXPECT_NEAR(wrapped(fit.sine.model.phaseRad - (t.phaseRad - kTwoPi * t.offsetPx)), 0.0,
                3 * fit.sine.phaseSeRad)
        << seed;
  }
  EXPECT_FALSE(extractScurveLinearJoint(synthesise(g, ScanAxis::Outer, 0.0, t, 0.0, 1), ScanAxis::Outer, 0));
}

TEST(Scurve, AtEightDegreesTheOpticsMethodWorksAndTheCentreScaleFails) {
  const BenchGeometry g = paperGeometry();
  const Truth t;
  const double noise = 0.005;
  const auto scan = synthesise(g, ScanAxis::Outer, 8.0, t, noise, 8);
  const ScurveExtraction ex = *extractScurveOptics(scan, ScanAxis::Outer, g);
  const double centreScale = plateScalePxPerDeg(0.0, g.focalPx());
  const double midDeg = 8.0 + 0.5 * 149 * 0.0004;
  EXPECT_NEAR(ex.scalePxPerDeg / centreScale, 1.0 / std::pow(std::cos(midDeg * kPi / 180.0), 2), 1e-6);
  const ScurveFit fit = *fitScurve(ex);
  ASSERT_TRUE(fit.usable) << fit.reason;
  EXPECT_NEAR(fit.sine.model.amplitudePx, t.amplitudePx, 3 * fit.sine.amplitudeSePx);
  EXPECT_NEAR(wrapped(fit.sine.model.phaseRad - (t.phaseRad - kTwoPi * t.offsetPx)), 0.0,
              3 * fit.sine.phaseSeRad);
  EXPECT_LT(fit.sine.quality.residualStdPx, 1.2 * noise);

  // The same data with the centre's plate scale: true = c + scale * angle leaves a 2 % ramp
  // (0.06 px over the scan) in the errors.
  ScurveExtraction centre = ex;
  double meanDiff = 0.0;
  for (const ScanPosition& p : scan) meanDiff += p.meanPx - centreScale * p.commandedDeg;
  meanDiff /= static_cast<double>(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    centre.points[i].truePx = meanDiff + centreScale * scan[i].commandedDeg;
    centre.points[i].errorPx = scan[i].meanPx - centre.points[i].truePx;
  }
  // The errors differ from the optics' by the ramp (sec^2 - 1) per pixel, on top of the S-curve's
  // own (non-zero over 3.04 periods) trend.
  EXPECT_NEAR(errorTrend(centre) - errorTrend(ex), 1.0 / std::pow(std::cos(midDeg * kPi / 180.0), 2) - 1.0,
              5e-4);
  const ScurveFit wrong = *fitScurve(centre);
  EXPECT_GT(wrong.sine.quality.residualStdPx, 3.0 * noise);
}

TEST(Scurve, InnerAxisScansTheImageY) {
  BenchGeometryParams p = BenchGeometryParams::paperDefaults();
  p.signX = -1;  // must not matter for a y scan
  const BenchGeometry g = *BenchGeometry::create(p);
  const Truth t{0.05, 1.2, 0.0, -0.2};
  const auto scan = synthesise(g, ScanAxis::Inner, 0.5, t, 0.0, 1);
  const ScurveExtraction ex = *extractScurveOptics(scan, ScanAxis::Inner, g, t.alignmentPx);
  EXPECT_NEAR(ex.points.front().truePx, 511.5 + g.focalPx() * std::tan(0.5 * kPi / 180.0) - 0.2, 1e-9);
  const ScurveFit fit = *fitScurve(ex);
  EXPECT_NEAR(fit.sine.model.amplitudePx, 0.05, 1e-10);
  EXPECT_NEAR(fit.sine.model.phaseRad, 1.2, 1e-9);
}

TEST(Scurve, HarmonicAndWeightedFits) {
  const BenchGeometry g = paperGeometry();
  const Truth t;
  const ScurveExtraction ex =
      *extractScurveOptics(synthesise(g, ScanAxis::Outer, 0.0, t, 0.03, 5), ScanAxis::Outer, g);
  const ScurveFit fit = *fitScurve(ex, ScurveFitOptions{3, true});
  ASSERT_TRUE(fit.harmonic);
  EXPECT_EQ(fit.model().harmonics(), 3);
  EXPECT_TRUE(fit.sine.quality.weighted);
  EXPECT_NEAR(fit.harmonic->terms[0].amplitudePx, t.amplitudePx, 3 * fit.harmonic->terms[0].amplitudeSePx);
  EXPECT_NEAR(fit.harmonic->terms[1].amplitudePx, 0.0, 3.5 * fit.harmonic->terms[1].amplitudeSePx);
  const ScurveFit sineOnly = *fitScurve(ex);
  EXPECT_FALSE(sineOnly.harmonic);
  EXPECT_EQ(sineOnly.model().harmonics(), 1);
  ScurveExtraction zeroStd = ex;
  zeroStd.points[4].stdPx = 0.0;
  const auto refused = fitScurve(zeroStd, ScurveFitOptions{0, true});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("position 4"), std::string::npos);
}

TEST(Scurve, RefusesBadScans) {
  const BenchGeometry g = paperGeometry();
  const auto good = synthesise(g, ScanAxis::Outer, 0.0, Truth{}, 0.0, 1);
  EXPECT_FALSE(extractScurveLinear(std::vector<ScanPosition>{}, ScanAxis::Outer));
  EXPECT_FALSE(extractScurveOptics(std::span(good).first(1), ScanAxis::Outer, g));
  auto check = [&](auto change, const char* needle) {
    auto scan = good;
    change(scan);
    const auto a = extractScurveOptics(scan, ScanAxis::Outer, g);
    const auto b = extractScurveLinear(scan, ScanAxis::Outer);
    ASSERT_FALSE(a);
    ASSERT_FALSE(b);
    EXPECT_NE(a.error().message.find(needle), std::string::npos) << a.error().message;
  };
  check([](auto& s) { s[7].meanPx = std::nan(""); }, "position 7");
  check([](auto& s) { s[3].count = 0; }, "count 0");
  check([](auto& s) { s[2].stdPx = -1.0; }, "negative std");
  check([](auto& s) { s[9].commandedDeg = s[8].commandedDeg; }, "monotonic");
  check([](auto& s) { s[5].otherDeg = INFINITY; }, "angle");
  // A falling scan is fine.
  auto falling = good;
  std::reverse(falling.begin(), falling.end());
  EXPECT_TRUE(extractScurveOptics(falling, ScanAxis::Outer, g));
}

TEST(Scurve, FlagsAScanShorterThanOnePixel) {
  const BenchGeometry g = paperGeometry();
  const auto scan = synthesise(g, ScanAxis::Outer, 0.0, Truth{}, 0.0, 1, 20);  // 0.39 px
  const ScurveExtraction ex = *extractScurveLinear(scan, ScanAxis::Outer);
  EXPECT_FALSE(ex.usable);
  EXPECT_NE(ex.reason.find("less than one pixel"), std::string::npos);
  const auto fit = fitScurve(ex);
  ASSERT_TRUE(fit);
  EXPECT_FALSE(fit->usable);
  EXPECT_NE(fit->reason.find("extraction"), std::string::npos);
}

}  // namespace
}  // namespace sb::analysis
